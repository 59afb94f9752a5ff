"""The options `cedar CMD --help` lists are the ones docs/cli.md documents for CMD, and the other
way round.

    /usr/bin/python3 tests/cli/help_options_test.py CEDAR_BINARY SOURCE_DIR

For every command `cedar --help` lists (and `experiment accuracy`), each long option of its
`--help` must appear as `--option` in that command's sections of docs/cli.md (the `## cedar CMD`
or `### cedar CMD` sections, up to the next heading of the same or a higher level; csg, offset and
shell share "Operations") or in "Outputs and errors", which documents the options every command
that writes takes (`--format-version`). And every `--option` a command's section headings show in
their synopsis must be one its `--help` lists, so that a renamed or removed option cannot stay
documented.
"""
import os
import re
import subprocess
import sys


def help_options(cedar, words):
    p = subprocess.run([cedar] + words + ["--help"], capture_output=True, text=True,
                       encoding="utf-8")
    if p.returncode != 0:
        raise SystemExit(f"cedar {' '.join(words)} --help: exit {p.returncode}: {p.stderr}")
    # {long: short or None}; `-o,--output` is documented as `-o OUT`.
    options = {m.group(2): m.group(1) for m in
               re.finditer(r"^\s+(?:(-\w),)?(--[\w-]+)", p.stdout, re.M)}
    options.pop("--help", None)
    return options, p.stdout


def sections(markdown):
    """(level, heading, body) for every heading."""
    heads = [(m.start(), len(m.group(1)), m.group(2)) for m in
             re.finditer(r"^(#+)\s+(.*)$", markdown, re.M)]
    out = []
    for i, (start, level, title) in enumerate(heads):
        end = len(markdown)
        for j in range(i + 1, len(heads)):
            if heads[j][1] <= level:
                end = heads[j][0]
                break
        out.append((level, title, markdown[start:end]))
    return out


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    cedar, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    with open(os.path.join(source, "docs", "cli.md"), encoding="utf-8") as f:
        doc = f.read()
    secs = sections(doc)
    common = "".join(body for _, title, body in secs if title.startswith("Outputs and errors"))
    _, top = help_options(cedar, [])
    commands = re.findall(r"^  (\w+)\s", top.split("Subcommands:", 1)[1], re.M)
    failures = []
    checked = 0
    for command in commands:
        words = [command, "accuracy"] if command == "experiment" else [command]
        options, _ = help_options(cedar, words)
        name = "cedar " + " ".join(words)
        mine = [(title, body) for _, title, body in secs
                if re.match(re.escape(name) + r"\b", title)]
        if command in ("csg", "offset", "shell"):
            mine += [(t, b) for _, t, b in secs if t.startswith("Operations")]
        if not mine:
            failures.append(f"{name}: no section of docs/cli.md")
            continue
        text = "".join(body for _, body in mine) + common
        for option, short in sorted(options.items()):
            checked += 1
            forms = [option] + ([short] if short else [])
            if not any(re.search(r"(?<![\w-])" + re.escape(f) + r"(?![\w-])", text) for f in forms):
                failures.append(f"{name}: {option} (in --help) is not in its docs/cli.md section")
        for title, _ in mine:
            for option in re.findall(r"--[\w-]+", title):
                checked += 1
                if option not in options:
                    failures.append(f"{name}: docs/cli.md's heading shows {option}, "
                                    f"which --help does not list")
    print(f"{len(commands)} commands, {checked} options checked, {len(failures)} wrong")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
