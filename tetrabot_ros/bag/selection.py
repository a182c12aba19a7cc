"""
Which topics a recording or a playback takes: names, regular expressions, exclusions.

The rule of rosbag2 (``ros2 bag record`` and ``ros2 bag play``, Jazzy): without
topic names and without ``--regex`` every topic is taken; otherwise a topic named
or matched by the regex (``re.search``, anywhere in the name). Then
``--exclude-regex`` and ``--exclude-topics`` take topics out again, also named ones.
Hidden topics (a name part starting with ``_``) are left out of "every topic"
unless ``include_hidden``.
"""

import re
from typing import Iterable, Optional, Pattern


def compile_regex(text: str, what: str = 'regular expression') -> Optional[Pattern[str]]:
    """Return ``text`` compiled (None if empty); ValueError saying what is wrong with it."""
    if not text:
        return None
    try:
        return re.compile(text)
    except re.error as err:
        raise ValueError(f'{what} {text!r} is not a valid regular expression: {err}') from None


class TopicSelection:
    """The topics taken: ``wanted(name)`` applies the rule of the module docstring."""

    def __init__(self, topics: Iterable[str] = (), regex: str = '', exclude_regex: str = '',
                 exclude_topics: Iterable[str] = (), include_hidden: bool = True) -> None:
        """Compile the rule; ValueError if a regular expression does not compile."""
        self.topics = set(topics)
        self.regex = compile_regex(regex, '--regex')
        self.exclude_regex = compile_regex(exclude_regex, '--exclude-regex')
        self.exclude_topics = set(exclude_topics)
        self.every = not self.topics and self.regex is None
        self.include_hidden = include_hidden

    def wanted(self, name: str) -> bool:
        """Whether topic ``name`` is taken."""
        if name in self.exclude_topics:
            return False
        if self.exclude_regex is not None and self.exclude_regex.search(name):
            return False
        if name in self.topics or (self.regex is not None and self.regex.search(name)):
            return True
        if not self.every:
            return False
        return self.include_hidden or not any(p.startswith('_') for p in name.split('/'))
