#!/usr/bin/env python3
"""Citations of the design documents under docs/: list them, check them, rewrite the old forms.

Code, tests and docs cite the design as `docs/<file>.md <section>`, e.g. `docs/model.md 2.6`,
`docs/interfaces.md 3`, `docs/synthesis.md 4.1-4.2`, `docs/fmi.md 1.7`, `docs/model.md V13`,
`docs/synthesis.md Appendix A` (docs/README.md has the table). This script finds every such
citation in the repository's text files and fails when one names a file that does not exist or a
section that the document does not have (a heading `## 2.6 ...`, `### 5.4 ...`, `## Appendix A`,
or, for V-numbers, a row `| V13 | ...` of the validation table).

It also knows the old forms, from before the design lived in the repository (the specification
files `hssv-model.md`, `lpv-synthesis.md`, `fmi2-cs.md`, `interfaces.md`, `architecture.md` outside
the clone, cited as `hssv-model 2.6`, `interfaces.md §3`, `../shared/spec/architecture.md`, ...):
each of those is reported as pointing to a missing file, and `--fix` rewrites it to the new form
(the file name only, plus dropping a "section"/"§" between name and number), keeping the rest of
the text, line breaks and comment markers included.

    python3 scripts/check_doc_refs.py                 # check everything; exit 1 on a broken citation
    python3 scripts/check_doc_refs.py --list          # every citation, with its target
    python3 scripts/check_doc_refs.py --summary       # counts per file (old-form ones too)
    python3 scripts/check_doc_refs.py --fix synth/    # rewrite old forms under synth/, then check
    python3 scripts/check_doc_refs.py --allow-old synth/   # old forms under synth/ only warn

Paths restrict the files scanned (files, or folders with a trailing slash or not). The files are
git's tracked and untracked-but-not-ignored ones (every file below the root without git). A line
containing `doc-refs: ignore` is skipped, and so is everything between `doc-refs: off` and
`doc-refs: on` (for text that quotes the old forms, like the table in docs/README.md).
Python 3 standard library only.
"""

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# This file quotes every old form; it is never scanned.
SELF = "scripts/check_doc_refs.py"

# Old specification file -> design document.
OLD_TO_NEW = {
    "hssv-model": "docs/model.md",
    "lpv-synthesis": "docs/synthesis.md",
    "fmi2-cs": "docs/fmi.md",
    "interfaces": "docs/interfaces.md",
    "architecture": "docs/architecture.md",
    "README": "docs/README.md",
}
NEW_DOCS = sorted(set(OLD_TO_NEW.values()))

_SPEC_DIR_BARE = r"(?:(?:\.\./|/work/)?shared/spec)"
_SPEC_DIR = _SPEC_DIR_BARE[:-1] + "/)"
_OLD_NAME = (
    _SPEC_DIR + r"?(?:hssv-model(?:\.md)?|lpv-synthesis(?:\.md)?|fmi2-cs(?:\.md)?"
    r"|interfaces\.md|architecture\.md|README\.md)"
)
_NEW_NAME = r"docs/(?:model|synthesis|fmi|interfaces|architecture|README)\.md"
# Inside docs/, the documents cite each other by their bare names (relative links).
_SIBLING = r"(?:model|synthesis|fmi)\.md"
_DOC_NAMES = {"model.md", "synthesis.md", "fmi.md", "interfaces.md", "architecture.md"}
# Between the name and its section: a closing code marker, then blanks, or one line break with the
# next line's comment marker (Rust //, ///, //!, a string continuation \, #, *).
_SEP = r"(?:[ \t]+|[ \t]*\\?\n[ \t]*(?://[/!]?|#+|\*)?[ \t]*)"
_WORD = r"(?:(?:sections?|§|table|lesson|item|V-number)[ \t]*)?"
_REF = r"(?:§?(?:Appendix[ \t]+[A-Z]\b|V\d+\b|\d+(?:\.\d+)*(?![\w]|\.\d)))"
_LIST_SEP = r"(?:[ \t]*(?:,|/|-|–|\band\b)(?:[ \t]+|[ \t]*\\?\n[ \t]*(?://[/!]?|#+|\*)?[ \t]*)?)"
CITATION = re.compile(
    r"(?<![\w/.-])"
    r"(?P<name>" + _NEW_NAME + r"|" + _OLD_NAME + r"|" + _SIBLING + r"|" + _SPEC_DIR_BARE + r"/?)"
    r"(?![\w-])"
    r"(?:(?P<close>`|</code>)?(?P<sep>" + _SEP + r")(?P<word>" + _WORD + r")"
    r"(?P<refs>" + _REF + r"(?:" + _LIST_SEP + _REF + r")*))?"
)
REF = re.compile(_REF.replace("§?", "§?(?P<r>") + ")")
HEADING = re.compile(r"^#{1,6}[ \t]+(?:§[ \t]*)?(?P<id>\d+(?:\.\d+)*|Appendix[ \t]+[A-Z])\b")
VROW = re.compile(r"^\|[ \t]*(?P<id>V\d+)[ \t]*\|")
ITEM = re.compile(r"^[ \t]*(?P<id>\d+)\.[ \t]")
SKIP_SUFFIXES = {".png", ".jpg", ".gif", ".pdf", ".fmu", ".ssp", ".zip", ".so", ".a", ".rlib"}


def new_name(name):
    """The design document an old or new citation name points to (None: not a citation)."""
    if name.startswith("docs/"):
        return name
    if re.fullmatch(_SPEC_DIR_BARE + "/?", name):
        return "docs/"
    base = re.sub(_SPEC_DIR, "", name)
    base = base[:-3] if base.endswith(".md") else base
    return OLD_TO_NEW.get(base)


def is_old(name):
    return not name.startswith("docs/")


def files(paths):
    """Text files to scan, relative to ROOT, restricted to `paths` when given."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=ROOT, check=True, capture_output=True,
        ).stdout.decode()
        names = sorted({n for n in out.split("\0") if n})
    except (OSError, subprocess.CalledProcessError):
        names = sorted(
            str(Path(d, f).relative_to(ROOT))
            for d, _, fs in os.walk(ROOT)
            if not any(p in Path(d).parts for p in (".git", "target", ".venv", "out"))
            for f in fs
        )
    if paths:
        wanted = [os.path.relpath(os.path.abspath(p), ROOT).rstrip("/") for p in paths]
        wanted = ["" if w == "." else w for w in wanted]
        names = [n for n in names if any(w == "" or n == w or n.startswith(w + "/") for w in wanted)]
    return [
        n for n in names
        if n != SELF and Path(n).suffix not in SKIP_SUFFIXES and (ROOT / n).is_file()
    ]


def read_text(rel):
    try:
        data = (ROOT / rel).read_bytes()
    except OSError:
        return None
    if b"\0" in data:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


_sections_cache = {}


def sections(doc):
    """Section ids of a design document, and the numbers of its numbered list items (for
    `lesson 10`, `item 7`); None when it does not exist."""
    if doc not in _sections_cache:
        text = read_text(doc) if (ROOT / doc).is_file() else None
        if text is None:
            _sections_cache[doc] = None
        else:
            ids, items = set(), set()
            fence = False
            for line in text.splitlines():
                if line.lstrip().startswith("```"):
                    fence = not fence
                    continue
                if fence:
                    continue
                m = HEADING.match(line) or VROW.match(line)
                if m:
                    ids.add(re.sub(r"[ \t]+", " ", m.group("id")))
                m = ITEM.match(line)
                if m:
                    items.add(m.group("id"))
            _sections_cache[doc] = (ids, items)
    return _sections_cache[doc]


def ignored_spans(text):
    """Character ranges to skip: `doc-refs: ignore` lines and `doc-refs: off` ... `on` regions."""
    spans, pos, off_start = [], 0, None
    for line in text.splitlines(keepends=True):
        end = pos + len(line)
        if off_start is None and "doc-refs: off" in line:
            off_start = pos
        elif off_start is not None and "doc-refs: on" in line:
            spans.append((off_start, end))
            off_start = None
        elif "doc-refs: ignore" in line:
            spans.append((pos, end))
        pos = end
    if off_start is not None:
        spans.append((off_start, len(text)))
    return spans


def in_docs(path):
    return path.startswith("docs/")


class Citation:
    def __init__(self, path, text, m):
        self.path = path
        self.match = m
        self.line = text.count("\n", 0, m.start()) + 1
        self.name = m.group("name")
        self.refs = [re.sub(r"[ \t]+", " ", r.group("r")) for r in REF.finditer(m.group("refs") or "")]
        if in_docs(path) and self.name in _DOC_NAMES:
            self.target, self.old = "docs/" + self.name, False
        else:
            self.target, self.old = new_name(self.name), is_old(self.name)

    def text(self):
        return re.sub(r"\s+", " ", self.match.group(0))

    def problems(self):
        if self.old:
            return [f"old form: the file is not in the repository (--fix rewrites it to {self.target})"]
        if self.target == "docs/":
            return [] if (ROOT / "docs").is_dir() else ["docs/ does not exist"]
        found = sections(self.target)
        if found is None:
            return [f"{self.target} does not exist"]
        word = (self.match.group("word") or "").strip()
        if word in ("lesson", "item"):
            return [f"{self.target} has no {word} {r}" for r in self.refs if r not in found[1]]
        return [f"{self.target} has no section {r}" for r in self.refs if r not in found[0]]

    def fixed(self):
        """The new-form text of this citation."""
        m = self.match
        out = self.target
        if m.group("refs") is not None:
            word = m.group("word") or ""
            # "hssv-model section 2" -> "docs/model.md 2", but "`hssv-model.md` section 2" keeps
            # its word: after a closing code marker the number would read as detached.
            if word.strip() in ("section", "sections", "§") and not m.group("close"):
                word = ""
            out += (m.group("close") or "") + m.group("sep") + word + m.group("refs")
        return out


def citations(path, text):
    spans = ignored_spans(text)
    for m in CITATION.finditer(text):
        if any(a <= m.start() < b for a, b in spans):
            continue
        name = m.group("name")
        if in_docs(path) and name in _DOC_NAMES:
            yield Citation(path, text, m)
            continue
        if new_name(name) is None or re.fullmatch(_SIBLING, name):
            continue
        if name == "README.md":  # a bare README.md is any README, not the specification's
            continue
        yield Citation(path, text, m)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="*", help="files or folders to scan (default: the repository)")
    ap.add_argument("--list", action="store_true", help="print every citation and its target")
    ap.add_argument("--summary", action="store_true", help="print the counts per file")
    ap.add_argument("--fix", action="store_true", help="rewrite old-form citations in place")
    ap.add_argument("--allow-old", action="append", default=[], metavar="PATH",
                    help="old-form citations in files under PATH only warn (repeatable)")
    args = ap.parse_args(argv)
    allow = [os.path.relpath(os.path.abspath(p), ROOT).rstrip("/") for p in args.allow_old]

    total = fixed = broken = warned = 0
    per_file = {}
    for rel in files(args.paths):
        text = read_text(rel)
        if text is None:
            continue
        found = list(citations(rel, text))
        if args.fix and any(c.old for c in found):
            parts, last = [], 0
            for c in found:
                if c.old:
                    parts.append(text[last:c.match.start()])
                    parts.append(c.fixed())
                    last = c.match.end()
                    fixed += 1
            parts.append(text[last:])
            text = "".join(parts)
            (ROOT / rel).write_text(text, encoding="utf-8")
            found = list(citations(rel, text))
        for c in found:
            total += 1
            stats = per_file.setdefault(rel, [0, 0])
            stats[0] += 1
            stats[1] += c.old
            problems = c.problems()
            lenient = c.old and any(rel == a or rel.startswith(a + "/") for a in allow)
            if args.list:
                state = "OK" if not problems else ("WARN" if lenient else "BROKEN")
                refs = " ".join(c.refs)
                print(f"{rel}:{c.line}: {c.text()} -> {c.target} {refs} [{state}]".rstrip())
            for p in problems:
                if lenient:
                    warned += 1
                else:
                    broken += 1
                if not args.list:
                    kind = "warning" if lenient else "error"
                    print(f"{rel}:{c.line}: {kind}: {c.text()!r}: {p}")
    if args.summary:
        for rel, (n, old) in sorted(per_file.items()):
            print(f"{n:5d} citations {old:5d} old form  {rel}")
    old_total = sum(old for _, old in per_file.values())
    print(
        f"check_doc_refs: {total} citations in {len(per_file)} files, {old_total} in the old form, "
        f"{broken} broken, {warned} warnings" + (f", {fixed} rewritten" if args.fix else ""),
        file=sys.stderr,
    )
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
