"""
The documentation's text as the tests read it: the README, then the pages of docs/.

The pages come in the order of their toctrees (docs/index.rst, then each page's own
toctree where it has one, depth first, as Sphinx orders them), and a page that includes
another file (MyST's ``{include}``, as docs/benchmarks.md includes benchmarks/README.md)
reads as that file. So what the README said in its order is, after the move to docs/,
the README and the pages in theirs.
"""

from pathlib import Path
import re

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
DOCS = ROOT / 'docs'
#: An rst ``.. toctree::`` with its indented body, or a MyST ```{toctree} fence.
_TOCTREE = re.compile(r'^\.\. toctree::\n((?:[ \t]+[^\n]*\n|\n)*)|^```\{toctree\}\n(.*?)^```',
                      flags=re.MULTILINE | re.DOTALL)
_INCLUDE = re.compile(r'^```\{include\} (\S+)\n```\n?', flags=re.MULTILINE)


def _source(name, base):
    """Return the page file of toctree entry ``name`` (``Title <name>`` too) below ``base``."""
    name = re.sub(r'^.*<(.+)>$', r'\1', name.strip())
    for suffix in ('.md', '.rst'):
        path = base / (name + suffix)
        if path.is_file():
            return path
    raise FileNotFoundError(f'toctree entry {name!r} below {base}: no .md or .rst page')


def toctree(page):
    """Return the pages ``page``'s toctrees list, in order (options and blanks skipped)."""
    entries = []
    for match in _TOCTREE.finditer(page.read_text()):
        for line in (match.group(1) or match.group(2)).splitlines():
            line = line.strip()
            if line and not line.startswith(':'):
                entries.append(_source(line, page.parent))
    return entries


def pages(root=None):
    """Return every page of the Sphinx tree in toctree order, ``root`` (docs/index) first."""
    root = root or DOCS / 'index.rst'
    found = [root]
    for child in toctree(root):
        found += pages(child)
    return found


def page_text(path):
    """Return the text of ``path`` with each MyST ``{include}`` replaced by the file."""
    return _INCLUDE.sub(lambda m: (path.parent / m.group(1)).read_text(), path.read_text())


def docs_text():
    """Return the README and every page, in toctree order, as one text."""
    return '\n'.join([README.read_text()] + [page_text(p) for p in pages()])


def node_page(node):
    """Return the page of ``node`` (a parameter table's name; ``model``: the model's)."""
    return DOCS / ('model.md' if node == 'model' else f'nodes/{node}.md')
