"""The docs cite only what the repository holds: every repository path that README.md, each
README.md below it, the crates' lib.rs front pages (`//!`) and docs/ name
exists in the checkout (git ls-files: tracked, or new and not ignored), and every `cargo ... -p PKG --example NAME` they give
has that example.

A word is taken for a repository path when it starts with ./ or ../, when its first component
is an entry of the repository's root, of the doc's directory or of the doc's crate (`plant/`,
`tests/reference.csv` beside a crate), or when it names a doc or a source file (.md, .rs, .py,
.sh) that is not one of the files a run writes. Globs (`scenarios/*.toml`) must match a file.
"""

import fnmatch
import re
import subprocess
import sys
from pathlib import PurePosixPath

import pytest

ROOT = PurePosixPath(__file__).parents[2]
# Files naodrl's commands write into a run directory, named in the docs as outputs.
WRITTEN = {"summary.md", "ablation.md"}
SOURCE = re.compile(r"\.(md|rs|py|sh)$")
WORD = re.compile(r"(?<![\w/.*{}-])((?:\.\.?/)*[\w.*-]+(?:/[\w.*{}-]+)*/?)")
EXAMPLE = re.compile(r"cargo [^`\n]*?-p ([\w-]+)[^`\n]*?--example ([\w-]+)")


def tracked():
    out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others",
                          "--exclude-standard"], capture_output=True,
                         check=True).stdout.decode()
    files = {f for f in out.split("\0") if f}
    dirs = {str(p) for f in files for p in PurePosixPath(f).parents if str(p) != "."}
    return files, dirs


FILES, DIRS = tracked()
ALL = FILES | DIRS


def entries(directory):
    """The names directly inside a tracked directory ('' is the root)."""
    prefix = f"{directory}/" if directory else ""
    return {p[len(prefix):].split("/")[0] for p in ALL if p.startswith(prefix)}


def docs():
    for f in sorted(FILES):
        p = PurePosixPath(f)
        if p.name == "README.md" or (f.startswith("docs/") and p.suffix == ".md") \
                or (p.name == "lib.rs" and p.parent.name == "src"):
            yield f


def crate_of(doc):
    for parent in PurePosixPath(doc).parents:
        if f"{parent}/Cargo.toml" in FILES:
            return str(parent)
    return ""


def text_of(doc):
    with open(ROOT / doc) as f:
        text = f.read()
    if doc.endswith(".rs"):
        text = "\n".join(line[3:].strip() for line in text.splitlines()
                         if line.startswith("//!"))
    return text


def resolve(base, word):
    """The repository-relative path `word` names from `base`, or None outside the repo."""
    parts = []
    for part in PurePosixPath(base, word).parts:
        if part == "..":
            if not parts:
                return None
            parts.pop()
        elif part != ".":
            parts.append(part)
    return "/".join(parts)


def exists(path):
    if any(c in path for c in "*{"):
        return any(fnmatch.fnmatch(f, path) for f in ALL)
    return path in ALL


def problems(doc):
    here = "/".join(PurePosixPath(doc).parent.parts)
    bases = list(dict.fromkeys([here, crate_of(doc), ""]))
    known = set().union(*(entries(b) for b in bases))
    text = text_of(doc)
    found = []
    for m in WORD.finditer(text):
        word = m.group(1).rstrip("/.")
        first = word.split("/")[0]
        relative = word.startswith(("./", "../"))
        bare_source = "/" not in word and SOURCE.search(word) and word not in WRITTEN
        if not (relative or first in known or (SOURCE.search(word) and "/" in word)
                or bare_source):
            continue
        if first.isupper() or first in ("DIR", "OUT"):
            continue
        candidates = [resolve(here, word)] if relative else [resolve(b, word) for b in bases]
        if "/" not in word and not relative:
            # A bare file name: beside the doc, in its crate, or anywhere in the repository.
            if any(PurePosixPath(f).name == word for f in FILES):
                continue
        if not any(c is not None and exists(c) for c in candidates):
            found.append(f"{doc}: `{word}` is not in the repository")
    for m in EXAMPLE.finditer(text):
        package, example = m.groups()
        dirs = [str(PurePosixPath(f).parent) for f in FILES if f.endswith("Cargo.toml")
                and f'name = "{package}"' in open(ROOT / f).read()]
        if not any(f"{d}/examples/{example}.rs" in FILES or f"{d}/examples/{example}/main.rs"
                   in FILES for d in dirs):
            found.append(f"{doc}: `-p {package} --example {example}` does not exist")
    return found


def test_every_path_a_doc_names_exists():
    assert list(docs()), "no docs found"
    bad = [p for doc in docs() for p in problems(doc)]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("text, word", [
    ("Units follow contract.md: mm", "contract.md"),
    ("after (`../shared/research-notes.md`)", "../shared/research-notes.md"),
    ("see `shared/research-notes.md`", "shared/research-notes.md"),
    ("in `plant/src/nothing.rs`", "plant/src/nothing.rs"),
    ("`cargo run -p naodrl-controller-fmu --example readme`", "--example readme"),
])
def test_a_missing_path_is_caught(monkeypatch, text, word):
    """The check itself: each kind of citation the docs had is found when it names nothing."""
    monkeypatch.setattr(sys.modules[__name__], "text_of", lambda doc: text)
    found = problems("plant/README.md")
    assert any(word in p for p in found), found
    monkeypatch.setattr(sys.modules[__name__], "text_of",
                        lambda doc: "see `plant/src/lib.rs`, `docs/notes.md`, ../README.md")
    assert problems("plant/README.md") == []
