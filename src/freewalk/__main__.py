import sys

from freewalk.cli import main

sys.exit(main())
