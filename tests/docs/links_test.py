"""The links between cedar's documents resolve: README.md and docs/*.md.

    /usr/bin/python3 tests/docs/links_test.py SOURCE_DIR

Fails, naming the document and line, for
* a repository path a document names (docs/…, src/…, include/…, tests/…, examples/…, apps/…,
  bench/…, python/…, experiments/…, scripts/…, cmake/…, fuzz/…) that does not exist — paths
  with wildcards or braces (`fig10_{4,7}_*.png`) are patterns and skipped, build/… outputs too;
* a picture (`<img src=…>`, `![…](…)`) that is not there;
* a markdown link to a section (`[…](#anchor)`, `[…](other.md#anchor)`) whose heading is not
  in the document;
* a named section, `NAME.md "Section"` (also `NAME.md, "Section"` and `NAME.md ("Section"`),
  that is neither a heading of NAME.md nor the **bold** or *italic* lead of one of its
  paragraphs;
* a bare `NAME.md` that is not a document of the repository (SPEC.md and DESIGN.md live in
  ../shared/ and are not checked).
"""
import glob
import os
import re
import sys

PATH_PREFIXES = ("docs/", "src/", "include/", "tests/", "examples/", "apps/", "bench/",
                 "python/", "experiments/", "scripts/", "cmake/", "fuzz/")
OUTSIDE = {"SPEC.md", "DESIGN.md"}


def anchor(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]", "", heading).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def squash(text):
    return " ".join(text.split()).lower()


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root = os.path.abspath(sys.argv[1])
    docs = [os.path.join(root, "README.md")] + sorted(glob.glob(os.path.join(root, "docs", "*.md")))
    texts = {os.path.relpath(d, root): open(d, encoding="utf-8").read() for d in docs}
    headings = {k: [squash(re.sub(r"[`*]", "", h)) for h in re.findall(r"^#+\s+(.*)$", t, re.M)]
                for k, t in texts.items()}
    squashed = {k: squash(t) for k, t in texts.items()}
    anchors = {k: {anchor(h) for h in re.findall(r"^#+\s+(.*)$", t, re.M)} for k, t in texts.items()}
    failures = []
    checked = 0

    def doc_key(name, here):
        for cand in (os.path.join(os.path.dirname(here), name), os.path.join("docs", name), name):
            cand = os.path.normpath(cand)
            if cand in texts:
                return cand
        return None

    for rel, text in texts.items():
        def fail(pos, what):
            failures.append(f"{rel}:{text.count(chr(10), 0, pos) + 1}: {what}")

        for m in re.finditer(r"(?<![\w/.\-])((?:" + "|".join(map(re.escape, PATH_PREFIXES)) +
                             r")[\w./*{},+\-]*)", text):
            path = m.group(1).rstrip(".,;:)")
            if any(c in path for c in "*{}") or path.endswith("/…"):
                continue
            checked += 1
            if not os.path.exists(os.path.join(root, path)):
                fail(m.start(), f"no such file or directory: {path}")
        for m in re.finditer(r'<img src="([^"]+)"|!\[[^\]]*\]\(([^)\s]+)\)', text):
            src = m.group(1) or m.group(2)
            checked += 1
            if not os.path.exists(os.path.join(root, os.path.dirname(rel), src)):
                fail(m.start(), f"no such picture: {src}")
        for m in re.finditer(r"\]\(([\w./\-]*)#([\w\-]+)\)", text):
            target = doc_key(m.group(1), rel) if m.group(1) else rel
            checked += 1
            if target is None or m.group(2) not in anchors[target]:
                fail(m.start(), f"no section #{m.group(2)} in {m.group(1) or rel}")
        for m in re.finditer(r"([\w\-]+\.md)`?\)?,?\s*\(?[\"“]([^\"”]+)[\"”]", text):
            target = doc_key(m.group(1), rel)
            if target is None:
                continue
            section = squash(m.group(2))
            checked += 1
            # a heading, or the bold / italic lead of a paragraph ("**Plain bounds** (…").
            if not any(section in h for h in headings[target]) and \
               "*" + section not in squashed[target]:
                fail(m.start(), f'no section "{m.group(2)}" in {target}')
        for m in re.finditer(r"(?<![\w/.\-])([\w\-]+\.md)\b", text):
            name = m.group(1)
            if name in OUTSIDE:
                continue
            checked += 1
            if doc_key(name, rel) is None and not os.path.exists(os.path.join(root, name)):
                fail(m.start(), f"no document {name}")
    print(f"{len(texts)} documents, {checked} references checked, {len(failures)} broken")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
