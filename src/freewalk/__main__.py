from freewalk.cli import run

run()
