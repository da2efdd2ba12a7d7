"""Render a page in Debian's headless Chromium and read back what a reader's browser shows:
every table's header cells and the cells of each row, whether every image loaded, and a screenshot
of the whole page cut into one picture per section (each h1 or h2 to the next)."""
import json
import re
import shutil
import subprocess

CHROMIUM = shutil.which("chromium")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--allow-file-access-from-files", "--virtual-time-budget=10000"]
HARNESS = """<!DOCTYPE html><html><body><pre id="out">pending</pre>
<iframe id="f" src="{url}" width="{width}" height="900" style="border:0"></iframe>
<script>
document.getElementById('f').onload = function() {{
  const d = this.contentDocument;
  document.getElementById('out').textContent = JSON.stringify({{
    images: Array.from(d.images).map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0]),
    tables: Array.from(d.querySelectorAll('table')).map(t => ({{
      header: Array.from(t.querySelectorAll('thead th')).map(c => c.textContent),
      rows: Array.from(t.rows).map(r => r.cells.length)}})),
    headings: Array.from(d.querySelectorAll('h1, h2')).map(h => h.textContent),
    tops: Array.from(d.querySelectorAll('h1, h2')).map(h => h.getBoundingClientRect().top),
    height: d.documentElement.scrollHeight,
    text: d.body.innerText.slice(0, 20000)}});
}};
</script></body></html>"""


WIDTH = 1200          # px, the page's width in both the DOM reading and the screenshot
MAX_HEIGHT = 16000    # px, Chromium's largest window


def render(page, workdir):
    """What Chromium shows of `page` (a file path): dict(images, tables, headings, text, sections),
    sections being [(heading, screenshot of that section)], and the screenshot of the whole page."""
    import html
    harness = workdir / "harness.html"
    harness.write_text(HARNESS.format(url=page.resolve().as_uri(), width=WIDTH))
    base = [CHROMIUM, *FLAGS, f"--user-data-dir={workdir / 'profile'}"]
    dom = subprocess.run(base + ["--dump-dom", harness.as_uri()], capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'<pre id="out">(.*?)</pre>', dom, re.S)
    seen = json.loads(html.unescape(m.group(1))) if m else None
    height = min(MAX_HEIGHT, seen["height"]) if seen else 2000
    shot = workdir / "page.png"
    subprocess.run(base + ["--hide-scrollbars", f"--window-size={WIDTH},{height}", f"--screenshot={shot}",
                           page.resolve().as_uri()], capture_output=True, timeout=180)
    if seen:
        seen["sections"] = cut_sections(shot, seen["headings"], seen["tops"], workdir)
    return seen, shot


def cut_sections(shot, headings, tops, workdir):
    """The page's screenshot cut at each heading: one PNG per section, [(heading, path)]."""
    import matplotlib.image as mpimg
    if not shot.exists():
        return []
    img = mpimg.imread(shot)
    ends = [int(t) for t in tops[1:]] + [img.shape[0]]
    out = []
    for k, (h, top, end) in enumerate(zip(headings, tops, ends)):
        part = img[max(0, int(top)):min(end, img.shape[0])]
        if len(part):
            p = workdir / f"section-{k:02d}.png"
            mpimg.imsave(p, part)
            out.append((h, p))
    return out
