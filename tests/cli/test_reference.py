"""docs/cli.md's synopsis, and README's command list, against the parser ``handretarget`` builds: a flag or a
subcommand cannot exist without its line, nor a line name a flag the parser lacks."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from handretarget.cli.main import build_parser

REPO_ROOT = Path(__file__).resolve().parents[2]
CLI_MD = REPO_ROOT / "docs" / "cli.md"
README = REPO_ROOT / "README.md"
SYNOPSIS_MARK = "<!-- not run: a synopsis"  # the marker above each synopsis block of cli.md
EVERY_COMMAND = {"-h", "--help", "--urdf-dir"}  # every command takes them; cli.md says so once, above the synopsis
FLAG = re.compile(r"(?<![\w-])--?[A-Za-z][\w-]*")
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)

Words = tuple[str, ...]


def command_tree(parser: argparse.ArgumentParser, path: Words = ()) -> dict[Words, argparse.ArgumentParser]:
    """Every command's parser by its words: () the program, ("experiments", "grasp") a nested one."""
    tree = {path: parser}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                tree |= command_tree(sub, (*path, name))
    return tree


TREE = command_tree(build_parser())
LEAVES = sorted(p for p, parser in TREE.items() if p and not parser._subparsers)


def options(path: Words) -> list[argparse.Action]:
    """The command's options but the ones every command takes."""
    return [a for a in TREE[path]._actions if a.option_strings and not EVERY_COMMAND & set(a.option_strings)]


def command_lines(text: str) -> list[str]:
    """The ``handretarget …`` lines of ``text`` (one per command: ``\\`` continuations joined)."""
    joined = re.sub(r"\\\n\s*", " ", text)
    return [line.strip() for line in joined.splitlines() if line.strip().startswith("handretarget ")]


def synopsis(markdown: str) -> list[str]:
    """The command lines of the fenced blocks marked ``<!-- not run: a synopsis … -->``."""
    lines = []
    for block in FENCE.finditer(markdown):
        above = markdown[: block.start()].rstrip().rsplit("\n", 1)[-1]
        if above.startswith(SYNOPSIS_MARK):
            lines += command_lines(block.group(1))
    return lines


def commands_of(line: str) -> list[Words]:
    """The commands a line is for: ``handretarget experiments tapping|bottle_cap …`` is for two."""
    paths: list[Words] = [()]
    for word in line.split()[1:]:
        longer = [(*p, name) for p in paths for name in word.split("|")]
        if not all(p in TREE for p in longer):
            break
        paths = longer
    return paths


def check_line(line: str) -> list[str]:
    """What is wrong with one command line: an unknown command, a flag its command lacks, a choice it lacks."""
    paths = commands_of(line)
    if not all(p in LEAVES for p in paths):
        return [f"{line!r}: names no command (the parser's: {[' '.join(p) for p in LEAVES]})"]
    problems = []
    words = line.replace("[", " ").replace("]", " ").split()
    for path in paths:
        by_flag = {s: a for a in TREE[path]._actions for s in a.option_strings}
        for i, word in enumerate(words):
            if not FLAG.fullmatch(word):
                continue
            if word not in by_flag:
                problems.append(f"{' '.join(path)}: {word} is not an option (the parser's: {sorted(by_flag)})")
                continue
            choices = by_flag[word].choices
            value = words[i + 1] if i + 1 < len(words) else ""
            if choices is None or not value or FLAG.fullmatch(value) or value == "|":
                continue
            shown = set(value.split("|"))
            if ("|" in value and shown != set(choices)) or not shown <= set(choices):
                problems.append(f"{' '.join(path)}: {word} {value}: the parser's choices are {'|'.join(choices)}")
    return problems


def documented_flags(lines: list[str]) -> dict[Words, set[str]]:
    flags: dict[Words, set[str]] = {}
    for line in lines:
        for path in commands_of(line):
            flags.setdefault(path, set()).update(FLAG.findall(line))
    return flags


def test_the_synopsis_has_every_command_and_option_of_the_parser():
    flags = documented_flags(synopsis(CLI_MD.read_text()))
    missing = [
        f"{' '.join(path)} {'/'.join(a.option_strings)}"
        for path in LEAVES
        for a in options(path)
        if path in flags and not flags[path] & set(a.option_strings)
    ]
    absent = [" ".join(p) for p in LEAVES if p not in flags]
    assert not absent, f"commands without a line in cli.md's synopsis: {absent}"
    assert not missing, f"options without their place in cli.md's synopsis: {missing}"


def test_cli_md_names_only_commands_options_and_choices_the_parser_has():
    markdown = CLI_MD.read_text()
    prose = FENCE.sub("", markdown)
    known = {s for parser in TREE.values() for a in parser._actions for s in a.option_strings}
    unknown = sorted(set(FLAG.findall(prose)) - known)
    assert not unknown, f"cli.md's text names flags no command has: {unknown}"
    examples = [line for block in FENCE.finditer(markdown) for line in command_lines(block.group(1))]
    problems = [problem for line in examples for problem in check_line(line)]
    assert not problems, "\n".join(problems)


def test_the_readme_lists_every_command():
    section = README.read_text().split("## Command line", 1)[1].split("\n## ", 1)[0]
    lines = [line for block in FENCE.finditer(section) for line in command_lines(block.group(1))]
    listed = {p for line in lines for p in commands_of(line)}
    absent = [" ".join(p) for p in LEAVES if p not in listed]
    assert not absent, f"commands missing from README's command list: {absent}"
    problems = [problem for line in lines for problem in check_line(line.split("#", 1)[0])]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    ("line", "problem"),
    [
        ("handretarget retarget IN -o OUT.npz [--smooth]", "retarget: --smooth is not an option"),
        ("handretarget retarget IN -o OUT.npz [--frame world|camera]", "the parser's choices are world|wrist"),
        ("handretarget experiment grasp", "names no command"),
        ("handretarget experiments tapping|bottle_cap [--objects a,b]", "tapping: --objects is not an option"),
    ],
)
def test_a_drifted_line_is_caught(line, problem):
    assert any(problem in p for p in check_line(line))
