#!/usr/bin/env python3
"""Documentation link check (Python 3, standard library only).

usage: check_links.py [PROJECT_ROOT]        (default: the folder two levels above this file)

Fails (exit 1, one line per problem, as FILE:LINE: message) when
  1. a relative Markdown link in README.md, CONTRIBUTING.md or docs/**/*.md points to a file
     that does not exist, or its #anchor names no heading of the target Markdown file;
  2. a comment in a source file (*.h, *.cpp, *.cmake, CMakeLists.txt, *.sh, *.py) names a
     docs/<something>.md file that does not exist;
  3. any tracked file names a folder that lies beside the project ("../<name>" for a <name>
     found next to PROJECT_ROOT when the check runs): the project must not depend on anything
     outside its own repository;
  4. any tracked file holds a machine path: PROJECT_ROOT's absolute path, or any path under the
     folder that holds it unless that is a shared folder such as /tmp (a data file written on one
     machine must not carry its folders);
  5. a table cell of README.md is longer than 200 characters (the README is a short index; the
     details belong on the page the row links to).
Exit 0 when everything resolves; 2 on usage errors.
"""
import os
import re
import subprocess
import sys

SELF = os.path.realpath(__file__)

LINK_RE = re.compile(r"(?<!\!)\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
IMAGE_RE = re.compile(r"!\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REF_DEF_RE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
DOC_PATH_RE = re.compile(r"(?<![\w./-])((?:\.\./)*docs/[\w./-]*?[\w-]\.md)\b")
SOURCE_SUFFIXES = (".h", ".hpp", ".cpp", ".cc", ".cmake", ".sh", ".py")


def tracked_files(root):
    """Files tracked by git (falls back to walking the tree when git is unavailable)."""
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "-z"], check=True,
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL).stdout
        files = [f for f in out.decode("utf-8", "replace").split("\0") if f]
        # Files added to the work tree but not committed yet count too.
        out = subprocess.run(["git", "-C", root, "ls-files", "-z", "--others", "--exclude-standard"],
                             check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL).stdout
        files += [f for f in out.decode("utf-8", "replace").split("\0") if f]
        return sorted(set(f for f in files if os.path.isfile(os.path.join(root, f))))
    except (OSError, subprocess.CalledProcessError):
        result = []
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = [d for d in dirnames if not d.startswith(".") and not d.startswith("build")]
            for name in filenames:
                result.append(os.path.relpath(os.path.join(dirpath, name), root))
        return sorted(result)


def read_text(path):
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError:
        return None
    if b"\0" in data[:8192]:
        return None  # binary
    return data.decode("utf-8", "replace")


def strip_code(lines):
    """Yields (line number, text) of a Markdown file outside fenced code blocks, with inline
    code spans removed (links inside code are not links)."""
    fence = None
    for number, line in enumerate(lines, 1):
        stripped = line.lstrip()
        marker = stripped[:3]
        if fence is None and marker in ("```", "~~~"):
            fence = marker
            continue
        if fence is not None:
            if stripped.startswith(fence):
                fence = None
            continue
        yield number, re.sub(r"(`+).*?\1", "", line)


def github_slug(heading):
    """The anchor GitHub gives a heading: inline markup dropped, lower case, punctuation other
    than '-' and '_' removed, spaces to '-'."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links -> their text
    text = text.replace("`", "").replace("*", "")
    text = re.sub(r"<[^>]+>", "", text).strip().lower()
    text = "".join(c for c in text if c.isalnum() or c in "-_ ")
    return text.replace(" ", "-")


_anchor_cache = {}


def anchors_of(path):
    if path not in _anchor_cache:
        text = read_text(path) or ""
        seen = {}
        anchors = set()
        for _, line in strip_code_keep_headings(text.splitlines()):
            m = re.match(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if not m:
                continue
            slug = github_slug(m.group(2))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            anchors.add(slug if n == 0 else "%s-%d" % (slug, n))
        for m in re.finditer(r"<a\s+(?:name|id)=\"([^\"]+)\"", text):
            anchors.add(m.group(1))
        _anchor_cache[path] = anchors
    return _anchor_cache[path]


def strip_code_keep_headings(lines):
    fence = None
    for number, line in enumerate(lines, 1):
        stripped = line.lstrip()
        marker = stripped[:3]
        if fence is None and marker in ("```", "~~~"):
            fence = marker
            continue
        if fence is not None:
            if stripped.startswith(fence):
                fence = None
            continue
        yield number, line


def is_external(target):
    return bool(re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target)) or target.startswith("//")


def check_markdown(root, rel, problems):
    path = os.path.join(root, rel)
    text = read_text(path)
    if text is None:
        return 0
    count = 0
    for number, line in strip_code(text.splitlines()):
        targets = [m.group(1) for m in LINK_RE.finditer(line)]
        targets += [m.group(1) for m in IMAGE_RE.finditer(line)]
        m = REF_DEF_RE.match(line)
        if m:
            targets.append(m.group(1))
        for target in targets:
            if is_external(target):
                continue
            count += 1
            file_part, _, anchor = target.partition("#")
            if file_part:
                resolved = os.path.normpath(os.path.join(os.path.dirname(path), file_part))
            else:
                resolved = path
            where = "%s:%d" % (rel, number)
            if not os.path.exists(resolved):
                problems.append("%s: link target '%s' does not exist" % (where, target))
                continue
            if not os.path.realpath(resolved).startswith(os.path.realpath(root) + os.sep):
                problems.append("%s: link target '%s' is outside the project" % (where, target))
                continue
            if anchor and resolved.endswith(".md") and os.path.isfile(resolved):
                if anchor not in anchors_of(resolved):
                    problems.append("%s: '%s' has no heading for anchor '#%s'" %
                                    (where, os.path.relpath(resolved, root), anchor))
    return count


def comment_text(rel, line, in_block):
    """The comment part of one source line (approximate, good enough for docs/ paths)."""
    name = os.path.basename(rel)
    if name == "CMakeLists.txt" or rel.endswith((".cmake", ".sh", ".py")):
        i = line.find("#")
        return (line[i:] if i >= 0 else ""), False
    # C and C++: // comments and /* ... */ blocks.
    out = ""
    rest = line
    while rest:
        if in_block:
            end = rest.find("*/")
            if end < 0:
                return out + rest, True
            out += rest[:end]
            rest = rest[end + 2:]
            in_block = False
            continue
        slash = rest.find("//")
        block = rest.find("/*")
        if slash >= 0 and (block < 0 or slash < block):
            return out + rest[slash:], False
        if block >= 0:
            rest = rest[block + 2:]
            in_block = True
            continue
        break
    return out, in_block


def check_source_comments(root, rel, problems):
    name = os.path.basename(rel)
    if not (name == "CMakeLists.txt" or rel.endswith(SOURCE_SUFFIXES)):
        return 0
    text = read_text(os.path.join(root, rel))
    if text is None:
        return 0
    count = 0
    in_block = False
    for number, line in enumerate(text.splitlines(), 1):
        comment, in_block = comment_text(rel, line, in_block)
        for m in DOC_PATH_RE.finditer(comment):
            doc = m.group(1)
            while doc.startswith("../"):
                doc = doc[3:]
            count += 1
            if not os.path.isfile(os.path.join(root, doc)):
                problems.append("%s:%d: comment names '%s', which does not exist" % (rel, number, doc))
    return count


def outside_pattern(root):
    """A regex matching "../<name>" for every entry beside the project root (the project itself
    excluded), or None when there is none; nothing outside the project is named in this file."""
    parent = os.path.dirname(os.path.realpath(root))
    own = os.path.basename(os.path.realpath(root))
    try:
        names = [e for e in os.listdir(parent) if e != own and not e.startswith(".")]
    except OSError:
        return None
    if not names:
        return None
    return re.compile(r"\.\./(%s)(?![\w.-])" % "|".join(re.escape(n) for n in sorted(names)))


# Folders that many unrelated paths share: when the project lies directly in one of them, only
# the project's own path counts as a machine path (the docs may show /tmp/srmpc-prefix, and a
# folder of that name may exist beside a clone in /tmp).
SHARED_PARENTS = ("/tmp", "/var/tmp", "/home", "/root", "/opt", "/srv", "/mnt", "/usr", "/usr/local")


def machine_path_pattern(root):
    """A regex matching the machine's paths around the project: its absolute path and, unless the
    parent folder is one of SHARED_PARENTS, anything under the parent folder (a neighbouring
    folder, or one that has since been removed). None when the project lies at the file-system
    root."""
    real = os.path.realpath(root)
    parent = os.path.dirname(real)
    if parent in ("", os.sep):
        return None
    paths = [re.escape(real) + r"(?![\w.-])"]
    if parent not in SHARED_PARENTS:
        paths.append(re.escape(parent + os.sep) + r"[\w.-][\w./-]*")
    return re.compile(r"(?<![\w.-])(?:%s)" % "|".join(paths))


def check_forbidden(root, rel, patterns, problems):
    path = os.path.join(root, rel)
    if os.path.realpath(path) == SELF:
        return
    text = read_text(path)
    if text is None:
        return
    outside, machine = patterns
    for number, line in enumerate(text.splitlines(), 1):
        m = outside.search(line) if outside is not None else None
        if m:
            problems.append("%s:%d: names '%s', outside the project (it must stand alone): %s" %
                            (rel, number, m.group(0), line.strip()[:120]))
        m = machine.search(line) if machine is not None else None
        if m:
            problems.append("%s:%d: holds the machine path '%s': %s" %
                            (rel, number, m.group(0), line.strip()[:120]))


README_CELL_LIMIT = 200


def check_readme_cells(root, problems):
    for number, line in enumerate(read_text(os.path.join(root, "README.md")).splitlines(), 1):
        if not line.lstrip().startswith("|"):
            continue
        for cell in line.strip().strip("|").split("|"):
            if len(cell.strip()) > README_CELL_LIMIT:
                problems.append("README.md:%d: a table cell of %d characters (at most %d)" %
                                (number, len(cell.strip()), README_CELL_LIMIT))


def main(argv):
    if len(argv) > 2 or (len(argv) == 2 and argv[1] in ("-h", "--help")):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root = os.path.abspath(argv[1] if len(argv) == 2 else os.path.join(os.path.dirname(SELF), "..", ".."))
    if not os.path.isfile(os.path.join(root, "README.md")):
        print("check_links.py: %s has no README.md (not the project root?)" % root, file=sys.stderr)
        return 2
    files = tracked_files(root)
    markdown = [f for f in files if f in ("README.md", "CONTRIBUTING.md") or
                (f.startswith("docs/") and f.endswith(".md"))]
    problems = []
    links = sum(check_markdown(root, f, problems) for f in markdown)
    refs = sum(check_source_comments(root, f, problems) for f in files)
    patterns = (outside_pattern(root), machine_path_pattern(root))
    for f in files:
        check_forbidden(root, f, patterns, problems)
    check_readme_cells(root, problems)
    for p in problems:
        print(p)
    print("check_links.py: %d Markdown files, %d links, %d docs/ references in comments, %d problem(s)" %
          (len(markdown), links, refs, len(problems)), file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
