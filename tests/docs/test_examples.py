"""Every code example in the README and the documentation runs.

Each page (``README.md``, ``docs/**/*.md``) is one test.  Its fenced blocks
run in the order they appear, in a fresh temporary folder that holds a copy
of ``examples/`` and ``configs/`` (so paths such as
``examples/data/starlink_chassis_brdf.csv`` resolve as they do in a clone):

- `` ```python `` blocks run in one namespace per page, in this process;
  a traceback names the page and the line in it;
- `` ```bash `` / `` ```sh `` / `` ```shell `` blocks run in one ``bash`` per
  page (``set -e -o pipefail``, so variables, the working folder and files
  carry from one block to the next); `` ```console `` blocks run their
  ``$ `` lines and ignore the rest (the output);
- a shell block whose fence has ``<!-- long-running -->`` on the line just
  before it is not run (the demo, installs, the full comparison).  Python
  blocks always run: keep them small.

Other fences (``toml``, ``text``, none) are not run.  ``docs/performance.md``
is left out: it is generated from the benchmarks' results and its commands
are the benchmarks themselves.

The shells inherit the test run's one cache folder (``BRDFFIT_CACHE_DIR``,
made empty at the start of the run by ``tests/conftest.py``, never ``$HOME``),
so a ``brdffit fit`` on a page loads what another page or a CLI test has
already compiled.
"""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import textwrap
import threading
import uuid
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LONG_RUNNING = "<!-- long-running -->"
PYTHON = {"python", "py", "python3"}
SHELL = {"bash", "sh", "shell", "console"}
GENERATED = {"docs/performance.md"}
COPIED = ("examples", "configs")
BLOCK_TIMEOUT = 600  # seconds; a page's blocks take seconds on a quiet machine

FENCE = re.compile(r"^(?P<indent> *)(?P<fence>`{3,}|~{3,})[ \t]*(?P<info>[^`\n]*)$")


@dataclass(frozen=True)
class Block:
    page: str
    line: int  # 1-based line of the first line of code
    lang: str
    code: str
    long_running: bool

    @property
    def where(self) -> str:
        return f"{self.page}:{self.line}"


def parse_blocks(text: str, page: str = "") -> list[Block]:
    """The fenced code blocks of a Markdown text, with their language, first code line and marker."""
    lines = text.splitlines()
    blocks, i = [], 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if not match:
            i += 1
            continue
        indent, fence = len(match["indent"]), match["fence"]
        info = match["info"].strip()
        lang = info.split()[0].lower() if info else ""
        marked = i > 0 and lines[i - 1].strip() == LONG_RUNNING
        body, j = [], i + 1
        while j < len(lines):
            closing = lines[j].strip()
            if closing.startswith(fence[0] * len(fence)) and not closing.strip(fence[0]):
                break
            line = lines[j]
            body.append(line[indent:] if line[:indent].strip() == "" else line.lstrip())
            j += 1
        blocks.append(Block(page, i + 2, lang, "\n".join(body) + "\n", marked))
        i = j + 1
    return blocks


def console_commands(code: str) -> str:
    """The commands of a console transcript: ``$ `` lines and their ``\\`` continuations; output dropped."""
    commands, continued = [], False
    for line in code.splitlines():
        if continued:
            commands.append(line)
        elif line.startswith("$ ") or line == "$":
            commands.append(line[2:])
        else:
            continue
        continued = line.rstrip().endswith("\\")
    return "\n".join(commands) + "\n"


def pages() -> list[str]:
    found = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    return [p.relative_to(ROOT).as_posix() for p in found if p.relative_to(ROOT).as_posix() not in GENERATED]


def runnable(page: str) -> list[Block]:
    blocks = parse_blocks((ROOT / page).read_text(encoding="utf-8"), page)
    return [b for b in blocks if b.lang in PYTHON or (b.lang in SHELL and not b.long_running)]


class Shell:
    """One ``bash`` for a page: blocks are sourced in turn, so state carries from one to the next."""

    def __init__(self, cwd: Path, env: dict[str, str]):
        self.cwd = cwd
        self.process = subprocess.Popen(
            ["bash", "--noprofile", "--norc"],
            cwd=cwd,
            env=env,
            text=True,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        self._send("set -e -o pipefail")

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.put(line)
        self.lines.put(None)

    def _send(self, text: str) -> None:
        self.process.stdin.write(text + "\n")
        self.process.stdin.flush()

    def run(self, block: Block) -> None:
        script = self.cwd / f".doc-block-{block.line}.sh"
        script.write_text(console_commands(block.code) if block.lang == "console" else block.code, encoding="utf-8")
        sentinel = f"--- doc block done {uuid.uuid4().hex} ---"
        self._send(f"source {script.name}; echo '{sentinel}'")
        output = []
        while True:
            try:
                line = self.lines.get(timeout=BLOCK_TIMEOUT)
            except queue.Empty:
                self.close()
                pytest.fail(f"{block.where}: the shell block ran past {BLOCK_TIMEOUT} s\n{''.join(output)[-4000:]}")
            if line is None:
                code = self.process.wait()
                pytest.fail(
                    f"{block.where}: the shell block failed (exit {code})\n{''.join(output)[-4000:]}", pytrace=False
                )
            if line.rstrip("\n") == sentinel:
                return
            output.append(line)

    def close(self) -> None:
        try:
            self.process.stdin.close()
        except OSError:
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self.reader.join(timeout=10)
        self.process.stdout.close()


def run_python(block: Block, namespace: dict) -> None:
    # pad with blank lines so a traceback's line numbers are the page's own
    code = compile("\n" * (block.line - 1) + block.code, str(ROOT / block.page), "exec")
    exec(code, namespace)  # noqa: S102 - running the documentation's own examples is the point


@pytest.mark.parametrize("page", [p for p in pages() if runnable(p)])
def test_examples_run(page, tmp_path, monkeypatch):
    for name in COPIED:
        shutil.copytree(ROOT / name, tmp_path / name)
    monkeypatch.chdir(tmp_path)
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env.setdefault("MPLBACKEND", "Agg")
    namespace: dict = {"__name__": "__doc_example__"}
    shell = None
    try:
        for block in runnable(page):
            if block.lang in PYTHON:
                run_python(block, namespace)
            else:
                shell = shell or Shell(tmp_path, env)
                shell.run(block)
    finally:
        if shell is not None:
            shell.close()
        import matplotlib.pyplot as plt

        plt.close("all")


def test_only_shell_blocks_are_marked_long_running():
    marked = [
        b.where
        for p in pages()
        for b in parse_blocks((ROOT / p).read_text(encoding="utf-8"), p)
        if b.long_running and b.lang not in SHELL
    ]
    assert not marked, f"only shell blocks may be marked {LONG_RUNNING}; python blocks always run: {marked}"


def test_the_readme_keeps_the_ci_test_command():
    commands = [b.code for b in parse_blocks((ROOT / "README.md").read_text(encoding="utf-8")) if b.lang in SHELL]
    assert any('pip install -e ".[test]" && python -m pytest' in c for c in commands)


def test_the_parser():
    text = textwrap.dedent(f"""\
        text
        ```python
        x = 1
        ```
        {LONG_RUNNING}
        ```bash
        brdffit demo
        ```
        - item
          ```console
          $ echo a \\
          b
          a b
          ```
        ````text
        ```
        ````
        """)
    blocks = parse_blocks(text, "page.md")
    assert [(b.lang, b.line, b.long_running) for b in blocks] == [
        ("python", 3, False),
        ("bash", 7, True),
        ("console", 11, False),
        ("text", 16, False),
    ]
    assert blocks[0].code == "x = 1\n"
    assert console_commands(blocks[2].code) == "echo a \\\nb\n"
    assert blocks[3].code == "```\n"
