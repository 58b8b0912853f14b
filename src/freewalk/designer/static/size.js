// Element sizes (CSS pixels) kept up to date by a ResizeObserver, so that a display frame
// never reads the layout: a read of clientWidth after the frame's own DOM writes (the HUD's
// numbers, the timeline's clock) forces the browser to lay the page out there and then.
export function watchSize(el) {
  const size = { w: el.clientWidth, h: el.clientHeight };
  new ResizeObserver(() => {
    size.w = el.clientWidth;
    size.h = el.clientHeight;
  }).observe(el);
  return size;
}
