"""JavaScript that the course's anywidget front ends share, written once.

Each widget's ESM starts with these pieces (``ESM = STYLE_ONCE + "..."``).
``STYLE_ONCE`` puts a widget's style sheet in the page once, however many of
its views the page shows:

>>> STYLE_ONCE.strip().splitlines()[0]
'function styleOnce(id, css) {  // one <style id=...> per page, whatever its views'
"""

__all__ = ["STYLE_ONCE"]

STYLE_ONCE = r"""
function styleOnce(id, css) {  // one <style id=...> per page, whatever its views
  if (document.getElementById(id)) return;
  const sheet = document.createElement("style");
  sheet.id = id;
  sheet.textContent = css;
  document.head.appendChild(sheet);
}
"""
