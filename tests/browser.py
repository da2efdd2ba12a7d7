"""Render a page in Debian's headless Chromium and read back what a reader's browser shows:
every table's header cells and the cells of each row, and whether every image loaded."""
import json
import re
import shutil
import subprocess

CHROMIUM = shutil.which("chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--allow-file-access-from-files", "--virtual-time-budget=10000"]
HARNESS = """<!DOCTYPE html><html><body><pre id="out">pending</pre>
<iframe id="f" src="{url}" width="1200" height="900"></iframe>
<script>
document.getElementById('f').onload = function() {{
  const d = this.contentDocument;
  document.getElementById('out').textContent = JSON.stringify({{
    images: Array.from(d.images).map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0]),
    tables: Array.from(d.querySelectorAll('table')).map(t => ({{
      header: Array.from(t.querySelectorAll('thead th')).map(c => c.textContent),
      rows: Array.from(t.rows).map(r => r.cells.length)}})),
    headings: Array.from(d.querySelectorAll('h1, h2')).map(h => h.textContent),
    text: d.body.innerText.slice(0, 20000)}});
}};
</script></body></html>"""


def render(page, workdir):
    """What Chromium shows of `page` (a file path): dict(images, tables, headings, text); and a screenshot."""
    harness = workdir / "harness.html"
    harness.write_text(HARNESS.format(url=page.resolve().as_uri()))
    base = [CHROMIUM, *FLAGS, f"--user-data-dir={workdir / 'profile'}"]
    dom = subprocess.run(base + ["--dump-dom", harness.as_uri()], capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'<pre id="out">(.*?)</pre>', dom, re.S)
    shot = workdir / "page.png"
    subprocess.run(base + ["--window-size=1200,2000", f"--screenshot={shot}", page.resolve().as_uri()],
                   capture_output=True, timeout=120)
    import html
    return json.loads(html.unescape(m.group(1))) if m else None, shot
