"""Runs the code blocks of README.md and docs/*.md, with Sybil (docs/testing.md, "The docs run").

Sybil finds the fenced blocks and the HTML-comment directives before them, and honours its own
`<!-- skip: next "why" -->` for a block that is illustrative only. The evaluators here run each
page's blocks in order, in a fresh folder that looks like a checkout (its top-level entries are
links to this one), with this venv's `dodgeshade` and `python` first on PATH:

- ```sh: the block is one bash script (set -e -o pipefail): every command must succeed.
- ```python: the block runs as `python -c BLOCK` in that folder.
- ```text after `<!-- docs-test: output -->`: the combined stdout and stderr of the block
  before it, compared as doctest does with ELLIPSIS and NORMALIZE_WHITESPACE (`...` matches
  anything; a time, a number before `s`, `ms`, `frames/s` or `ticks/s`, stands for any time);
  a last line `[exit N]` expects that exit status instead of 0.

Directives before a block (`<!-- docs-test: WORDS -->`, several may stand one after another):
- `slow`: a long block; it runs in the slow suite only (with the page's other blocks).
- `replace "OLD" "NEW"`: the documented substitution for a reduced size: OLD must occur in the
  block (else the directive is stale and fails) and is replaced by NEW before it runs.
- `file PATH`: write the block to PATH instead of running it (any language).
- `before "COMMAND"`, `after "COMMAND"`: shell commands run before and after the block.
- `cd DIR`: run the block and its after commands in DIR (relative to the page's folder, where
  the before commands run; `../project` is beside it, outside any checkout).

The folder's tests/ is a folder of its own (its entries link to the checkout's), so a block
that writes a file at tests/ writes it there; nothing may write under tests/golden/.
"""

import doctest
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from unittest import SkipTest

from sybil import Document, Example, Region
from sybil.parsers.markdown import CodeBlockParser, SkipParser
from sybil.parsers.markdown.lexers import DirectiveInHTMLCommentLexer

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUN_LANGUAGES = ("sh", "python")
FILE_LANGUAGES = ("toml", "ini", "json", "yaml")
QUICK_TIMEOUT = 120
SLOW_TIMEOUT = 900
EXIT_LINE = re.compile(r"\[exit (\d+)\]\s*\Z")
TIME = re.compile(r"\b\d[\d,]*(?:\.\d+)? (s|ms|frames/s|ticks/s)\b")


def times_as_any(text: str) -> str:
    """A shown run's times are that run's: compare every time as `<time> UNIT`."""
    return TIME.sub(lambda m: f"<time> {m.group(1)}", text)


@dataclass
class Block:
    """One code block and the directives that stand before it."""

    line: int
    language: str
    source: str
    slow: bool = False
    replace: list[tuple[str, str]] = field(default_factory=list)
    file: str | None = None
    before: list[str] = field(default_factory=list)
    after: list[str] = field(default_factory=list)
    expects_output: bool = False
    cd: str = "."

    @property
    def runs(self) -> bool:
        """Whether the block is run (or written, or compared); other blocks are for reading."""
        return self.language in RUN_LANGUAGES or self.expects_output or self.file is not None


def directive_words(example: Example) -> list[str]:
    return shlex.split(example.parsed)


class Page:
    """A page's blocks, run in order in `workdir`; `slow` says whether the long ones run too."""

    def __init__(self, path: Path, workdir: Path | None = None, slow: bool = False):
        self.path = path
        self.workdir = workdir
        self.slow = slow
        self.pending: list[list[str]] = []
        self.last: subprocess.CompletedProcess | None = None  # the block an output block checks
        self.ran: list[int] = []
        self.previous_slow = False
        self.skipped: list[tuple[int, str]] = []
        self.sybil_skip = SkipParser()
        parsers = [self.directives, self.sybil_skip]
        parsers += [CodeBlockParser(language, self.evaluate) for language in (*RUN_LANGUAGES, *FILE_LANGUAGES)]
        parsers.append(CodeBlockParser("text", self.evaluate))
        self.document = Document.parse(str(path), *parsers)

    def directives(self, document: Document):
        lexer = DirectiveInHTMLCommentLexer(directive="docs-test")
        for lexed in lexer(document):
            yield Region(lexed.start, lexed.end, lexed.lexemes["arguments"], self.note)

    def note(self, example: Example) -> None:
        words = directive_words(example)
        known = {"slow": 1, "replace": 3, "file": 2, "before": 2, "after": 2, "output": 1, "cd": 2}
        if not words or known.get(words[0]) != len(words):
            raise ValueError(f"{self.where(example.line)}: unknown or malformed directive {example.parsed!r}")
        self.pending.append(words)

    def where(self, line: int) -> str:
        return f"{self.path.relative_to(ROOT)}:{line}"

    def block(self, example: Example) -> Block:
        language = example.region.lexemes["arguments"]
        found = Block(example.line, language, str(example.parsed))
        for words in self.pending:
            match words:
                case ["slow"]:
                    found.slow = True
                case ["replace", old, new]:
                    found.replace.append((old, new))
                case ["file", path]:
                    found.file = path
                case ["before", command]:
                    found.before.append(command)
                case ["after", command]:
                    found.after.append(command)
                case ["output"]:
                    found.expects_output = True
                case ["cd", folder]:
                    found.cd = folder
        self.pending = []
        return found

    def blocks(self) -> list[Block]:
        """Every block and its directives, without running anything (for collecting the tests)."""
        found = []
        for example in self.document:
            if example.region.evaluator == self.note:
                self.note(example)
            elif example.region.evaluator == self.evaluate:
                block = self.block(example)
                if block.expects_output and found:
                    block.slow = block.slow or found[-1].slow  # the output of a long block
                found.append(block)
        self.pending = []
        return found

    def run(self) -> None:
        for example in self.document:
            try:
                example.evaluate()
            except SkipTest as skip:
                self.pending = []
                self.skipped.append((example.line, str(skip)))
        self.settle()

    # -- evaluating one block

    def evaluate(self, example: Example) -> None:
        block = self.block(example)
        if block.expects_output:
            block.slow = block.slow or self.previous_slow
        else:
            self.previous_slow = block.slow
        if block.slow and not self.slow:
            return
        source = block.source
        for old, new in block.replace:
            if old not in source:
                raise AssertionError(f"{self.where(block.line)}: replace {old!r}: the block no longer says it")
            source = source.replace(old, new)
        for command in block.before:
            self.shell(block, command, check=True, cwd=self.workdir)
        if block.expects_output:
            self.check_output(block, source)
            return
        elif block.file:
            target = self.workdir / block.cd / block.file
            target.parent.mkdir(parents=True, exist_ok=True)
            (self.workdir / block.cd).mkdir(parents=True, exist_ok=True)
            target.write_text(source)
        elif block.language in RUN_LANGUAGES:
            self.settle()
            if block.language == "sh":
                done = self.shell(block, source, check=False)
            else:
                done = self.execute(block, [sys.executable, "-c", source], check=False)
            self.last, self.last_block = done, block
            self.last_status, self.last_out = done.returncode, done.stdout[-4000:]
        else:
            return  # a file format shown for reading (toml, yaml, ...): nothing to run
        for command in block.after:
            self.shell(block, command, check=True)
        self.ran.append(block.line)

    def environment(self) -> dict:
        env = dict(os.environ)
        env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
        env["HOME"] = str(self.workdir / "home")
        env.pop("PYTHONPATH", None)
        return env

    def shell(self, block: Block, script: str, check: bool, cwd: Path | None = None) -> subprocess.CompletedProcess:
        prelude = "set -e -o pipefail\ntrap 'echo \"docs-test: this command failed: $BASH_COMMAND\" >&2' ERR\n"
        return self.execute(block, ["bash", "-c", prelude + script], check, cwd)

    def execute(
        self, block: Block, argv: list[str], check: bool, cwd: Path | None = None
    ) -> subprocess.CompletedProcess:
        (self.workdir / "home").mkdir(exist_ok=True)
        done = subprocess.run(
            argv,
            cwd=cwd or self.workdir / block.cd,
            env=self.environment(),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=SLOW_TIMEOUT if self.slow else QUICK_TIMEOUT,
        )
        if check and done.returncode != 0:
            raise AssertionError(
                f"{self.where(block.line)}: the {block.language} block exits {done.returncode}:\n{done.stdout[-4000:]}"
            )
        return done

    def settle(self) -> None:
        """The block before either succeeded or had its status judged by the output shown after it."""
        if self.last is not None and self.last.returncode != 0:
            block, self.last = self.last_block, None
            raise AssertionError(
                f"{self.where(block.line)}: the {block.language} block exits {self.last_status}:\n{self.last_out}"
            )
        self.last = None

    def check_output(self, block: Block, shown: str) -> None:
        if self.last is None:
            raise AssertionError(f"{self.where(block.line)}: an output block follows no block that ran")
        status = 0
        exit_line = EXIT_LINE.search(shown)
        if exit_line:
            status = int(exit_line.group(1))
            shown = shown[: exit_line.start()]
        got = times_as_any(
            "".join(line for line in self.last.stdout.splitlines(True) if not line.startswith("docs-test:"))
        )
        shown = times_as_any(shown)
        checker = doctest.OutputChecker()
        flags = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
        problems = []
        if self.last.returncode != status:
            problems.append(f"exit status {self.last.returncode}, the page shows {status}")
        if not checker.check_output(shown, got, flags):
            problems.append(checker.output_difference(doctest.Example("", shown), got, flags))
        self.last = None
        self.ran.append(block.line)
        if problems:
            raise AssertionError(
                f"{self.where(block.line)}: the output differs from the page's:\n" + "\n".join(problems)
            )


def make_workdir(path: Path) -> Path:
    """A folder that looks like a checkout: a link to each of this checkout's top-level entries."""
    path.mkdir(parents=True, exist_ok=True)
    for entry in ("configs", "scripts", "dodgeshade", "shaders", "assets", "docs"):
        (path / entry).symlink_to(ROOT / entry)
    (path / "tests").mkdir()
    for entry in (ROOT / "tests").iterdir():
        if entry.name != "__pycache__":
            (path / "tests" / entry.name).symlink_to(entry)
    (path / ".venv").symlink_to(Path(sys.executable).parent.parent)
    for entry in ("pyproject.toml", "README.md", "LICENSE"):
        (path / entry).symlink_to(ROOT / entry)
    return path
