"""
The README stays a front page, and the pages in docs/ hold the rest.

The README is short and links every node's page (topics, services, parameters), so a
newcomer reaches any of them in one click; every page is in a toctree (test/doctext.py
reads them in that order, and ``./run docs`` would warn about one outside); no page
speaks of the project's work items or of folders outside the repository.
"""

import re

from doctext import DOCS, docs_text, node_page, pages, README, ROOT
from tetrabot_ros.ros.parameters import NODES

README_MAX_LINES = 250


def test_the_readme_is_short():
    lines = README.read_text().count('\n')
    assert lines < README_MAX_LINES, f'README.md has {lines} lines; move text to docs/'


def test_the_readme_links_every_node_page():
    text = README.read_text()
    for node in NODES:
        link = node_page(node).relative_to(ROOT).as_posix()
        assert node_page(node).is_file(), f'{node}: no page {link}'
        assert f']({link})' in text or f']({link}#' in text, f'README.md does not link {link}'


def test_every_readme_link_into_the_repository_exists():
    links = re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', README.read_text())
    missing = [link for link in links if '://' not in link and not (ROOT / link).exists()]
    assert not missing, missing


def test_every_page_is_in_a_toctree():
    listed = set(pages())
    sources = {p for p in DOCS.rglob('*') if p.suffix in ('.md', '.rst')
               and '_build' not in p.parts}
    assert sources - listed == set(), 'pages outside every toctree'


def test_the_docs_speak_of_no_work_items_or_folders_outside_the_repository():
    text = docs_text()
    found = re.findall(r'.{0,40}(?:\bissues? \d+|\bissue\'s|\bLast session|\.\./shared|'
                       r'\bshared/lab-pc).{0,40}', text, flags=re.IGNORECASE)
    assert not found, found
