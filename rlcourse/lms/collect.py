"""``python -m rlcourse collect EXPORT.zip --lms moodle|canvas --out submissions/``.

Turns an LMS's "download all submissions" zip into the class folder the grader reads
(``submissions/<student>/<NN_name>.ipynb``), without dropping anything:

- every notebook is named as the course notebook its metadata (``rlcourse.notebook``) says it
  is, or, when the metadata is gone, as its file name says (``02_dqn (1).ipynb``,
  ``02_dqn-1.ipynb`` → ``02_dqn.ipynb``);
- when a student handed in the same notebook more than once, the newest copy is graded and the
  older ones go to ``_unmatched/<student>/``;
- a student's other files (PDFs, unknown notebooks, Moodle's online text) are copied into the
  student's folder under their own names, where ``grade`` lists them as stray rows;
- a file that cannot be attributed to a student goes to ``_unmatched/``;
- ``students.csv`` records each folder's LMS name, identifier (Moodle participant number,
  Canvas user id) and late flag, which ``export-grades`` needs; ``collect_report.md`` lists
  where every file of the zip went and why.

Export layouts read (the student's part of each path):

Moodle (assignment → "Download all submissions"; the number is the participant number that
the assignment's grading worksheet calls "Participant N")::

    Full Name_123_assignsubmission_file/02_dqn.ipynb       (folders, Moodle ≥ 4.1)
    Full Name_123_assignsubmission_file_/02_dqn.ipynb      (folders, Moodle 3.1-4.0)
    Full Name_123_assignsubmission_file_02_dqn.ipynb       ("download in folders" off)
    Full Name_123_assignsubmission_onlinetext_/onlinetext.html

Canvas (assignment → "Download submissions"; user id, then attachment id, then the file's
display name, which Canvas suffixes ``-1``, ``-2`` when the student uploaded that name
before)::

    lastfirst_4567_890123_02_dqn.ipynb
    lastfirst_LATE_4567_890124_02_dqn-1.ipynb
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import re
import sys
import unicodedata
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

__all__ = [
    "COLLECT_ENTRIES",
    "Collected",
    "ExportFile",
    "collect",
    "course_notebooks",
    "identify_notebook",
    "parse_canvas",
    "parse_moodle",
    "safe_name",
]

LMSES = ("moodle", "canvas")
ROSTER = "students.csv"
REPORT = "collect_report.md"
UNMATCHED = "_unmatched"
COLLECT_ENTRIES = frozenset({ROSTER, REPORT, UNMATCHED})  # not students: the grader skips them
MAX_MEMBER_BYTES = 256 * 1024 * 1024
SKIPPED_PARTS = {"__MACOSX", ".ipynb_checkpoints", ".DS_Store"}

# Moodle: "<name>_<participant>_assignsubmission_<plugin>" as a folder (with or without the
# trailing "_"), or as a prefix of the file name when "download submissions in folders" is off.
_MOODLE_DIR = re.compile(
    r"^(?P<name>.*)_(?P<id>\d+)_assign(?P<kind>submission|feedback)_(?P<plugin>[a-z]+)_?$"
)
_MOODLE_FLAT = re.compile(
    r"^(?P<name>.*)_(?P<id>\d+)_assign(?P<kind>submission|feedback)_(?P<plugin>[a-z]+)_(?P<file>.+)$"
)
# Canvas: "<lastfirst>[_LATE]_<user id>_<attachment id>_<display name>"; lastfirst is the
# sortable name without punctuation (it can be empty when the name has no Latin letters).
_CANVAS = re.compile(r"^(?P<name>[^_]*)_(?:(?P<late>LATE)_)?(?P<id>\d+)_(?P<seq>\d+)_(?P<file>.+)$")
# The copy suffixes an OS or an LMS adds to a file name: "02_dqn (1)", "02_dqn-1", "02_dqn_1"
_COPY_SUFFIX = re.compile(r"(?:\s*\(\d+\)|-\d+|_\d+)$")


@dataclass
class ExportFile:
    """One file of the export and who handed it in (``student_id`` is ``""`` if unknown)."""

    member: str  # its path in the zip
    filename: str  # the name the student gave it
    student_id: str = ""
    student_name: str = ""
    late: bool = False
    order: tuple = ()  # larger is newer
    data: bytes = b""


@dataclass
class Collected:
    """What :func:`collect` did: roster rows and one report line per file of the export."""

    students: list[dict[str, str]] = field(default_factory=list)
    placed: list[tuple[str, str, str]] = field(default_factory=list)  # member, destination, why
    unmatched: list[tuple[str, str, str]] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.unmatched


def parse_moodle(member: str) -> dict[str, str] | None:
    """Student name, participant number and file name of a Moodle export path, or None."""
    parts = PurePosixPath(member).parts
    if not parts:
        return None
    for depth, part in enumerate(parts[:-1]):  # a folder per student and plugin
        m = _MOODLE_DIR.match(part)
        if m:
            inner = "/".join(parts[depth + 1 :])
            return {**m.groupdict(), "file": inner}
    m = _MOODLE_FLAT.match(parts[-1])
    return m.groupdict() if m else None


def parse_canvas(member: str) -> dict[str, str | None] | None:
    """Sortable name, LATE flag, user id, attachment id and file name of a Canvas path."""
    m = _CANVAS.match(PurePosixPath(member).name)
    return m.groupdict() if m else None


def safe_name(text: str, fallback: str) -> str:
    """A folder name that is the same on every OS: ASCII letters, digits, ``-`` and ``_``.

    ``"Zoë Ångström"`` → ``"zoe_angstrom"``; a name with no Latin letters at all
    (``"王芳"``) gives ``fallback``.
    """
    ascii_text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    slug = re.sub(r"[^A-Za-z0-9]+", "_", ascii_text).strip("_").lower()[:60]
    return slug or fallback


def _safe_file(name: str) -> str:
    """A file name safe on every OS (keeps the extension)."""
    path = PurePosixPath(name.replace("\\", "/")).name
    stem, suffix = (path[: -len(PurePosixPath(path).suffix)], PurePosixPath(path).suffix)
    if not stem:
        stem, suffix = path, ""
    return safe_name(stem, "file") + re.sub(r"[^A-Za-z0-9.]", "", suffix.lower())


def course_notebooks(course_dir: str | Path) -> list[str]:
    """The course's notebook names (``NN_name``) from the official notebooks in ``course_dir``."""
    names = sorted(p.stem for p in Path(course_dir).glob("[0-9][0-9]_*.ipynb"))
    if not names:
        raise FileNotFoundError(
            f"no course notebooks (NN_name.ipynb) in {course_dir}; pass --course DIR"
        )
    return names


def identify_notebook(data: bytes, filename: str, known: list[str] | set[str]) -> str | None:
    """The course notebook a file is: its ``rlcourse.notebook`` metadata, else its file name."""
    if not filename.lower().endswith(".ipynb"):
        return None
    try:
        meta = json.loads(data.decode("utf-8")).get("metadata", {})
        claimed = meta.get("rlcourse", {}).get("notebook")
    except (ValueError, AttributeError):
        claimed = None
    if isinstance(claimed, str) and claimed in known:
        return claimed
    stem = PurePosixPath(filename).name[: -len(".ipynb")].strip()
    while stem not in known and _COPY_SUFFIX.search(stem):
        stem = _COPY_SUFFIX.sub("", stem)
    return stem if stem in known else None


def _read_export(path: Path) -> list[tuple[zipfile.ZipInfo, bytes]]:
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path} is not a readable zip file ({exc})") from exc
    members = []
    with archive:
        for info in archive.infolist():
            parts = PurePosixPath(info.filename).parts
            if info.is_dir() or any(p in SKIPPED_PARTS or p.startswith("._") for p in parts):
                continue
            if info.file_size > MAX_MEMBER_BYTES:
                members.append((info, b""))  # reported as too large below
                continue
            members.append((info, archive.read(info)))
    return members


def _attribute(lms: str, info: zipfile.ZipInfo, data: bytes) -> ExportFile:
    member = info.filename
    entry = ExportFile(member, PurePosixPath(member).name, data=data)
    if lms == "moodle":
        found = parse_moodle(member)
        if found and found["kind"] == "submission":
            entry.student_id = found["id"]
            entry.student_name = found["name"].strip()
            entry.filename = found["file"]
            # Moodle keeps one attempt per student: newer upload = later time stamp
            entry.order = (tuple(info.date_time), member)
    else:
        found = parse_canvas(member)
        if found:
            entry.student_id = str(found["id"])
            entry.student_name = str(found["name"] or "")
            entry.late = found["late"] is not None
            entry.filename = str(found["file"])
            # Canvas numbers attachments in upload order; "name-2" is newer than "name-1"
            entry.order = (int(found["seq"]), tuple(info.date_time), member)
    return entry


def _unique(folder: str, taken: set[str], student_id: str) -> str:
    name = folder if folder not in taken else f"{folder}_{student_id}"
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def _free(folder: Path, name: str) -> Path:
    target = folder / name
    stem, suffix = target.stem, target.suffix
    n = 2
    while target.exists():
        target = folder / f"{stem}_{n}{suffix}"
        n += 1
    return target


def _no_student_fits(export: Path, lms: str, members: list) -> str:
    """Why an export none of whose files names a student cannot be collected: often the
    other LMS's zip."""
    said = f"no file in {export.name} follows {lms.capitalize()}'s export naming"
    for other in LMSES:
        fits = sum(bool(_attribute(other, info, data).student_id) for info, data in members)
        if other != lms and fits:
            return f"{said}, but {fits} follow {other.capitalize()}'s: use --lms {other}"
    return f"{said}; give the zip of the assignment's download-all-submissions, as the LMS made it"


def collect(
    export: str | Path, lms: str, out: str | Path, course_dir: str | Path = "course"
) -> Collected:
    """Unpack ``export`` (a Moodle or Canvas zip) into ``out``; see the module docstring."""
    if lms not in LMSES:
        raise ValueError(f"unknown LMS {lms!r}; use one of {', '.join(LMSES)}")
    known = course_notebooks(course_dir)
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        raise FileExistsError(f"{out} is not empty; collect into a new folder")
    members = _read_export(Path(export))
    result = Collected()
    entries = [_attribute(lms, info, data) for info, data in members]
    if entries and not any(e.student_id for e in entries):
        raise ValueError(_no_student_fits(Path(export), lms, members))
    too_big = {
        e.member
        for (info, _), e in zip(members, entries, strict=True)
        if info.file_size > MAX_MEMBER_BYTES
    }
    out.mkdir(parents=True, exist_ok=True)
    unmatched = out / UNMATCHED
    by_student: dict[str, list[ExportFile]] = {}
    for entry in entries:
        if entry.member in too_big:
            result.unmatched.append((entry.member, "", "larger than 256 MiB: not copied"))
        elif not entry.student_id:
            unmatched.mkdir(exist_ok=True)
            target = _free(unmatched, _safe_file(entry.member.replace("/", "_")))
            target.write_bytes(entry.data)
            why = f"the path does not follow {lms.capitalize()}'s export naming"
            result.unmatched.append((entry.member, str(target.relative_to(out)), why))
        else:
            by_student.setdefault(entry.student_id, []).append(entry)

    taken: set[str] = set()
    for student_id in sorted(by_student, key=lambda s: int(s)):
        files = by_student[student_id]
        name = next((f.student_name for f in files if f.student_name), "")
        folder = _unique(safe_name(name, f"student_{student_id}"), taken, student_id)
        home = out / folder
        home.mkdir()
        claims: dict[str, list[ExportFile]] = {}
        others: list[ExportFile] = []
        for f in files:
            notebook = identify_notebook(f.data, f.filename, known)
            (claims.setdefault(notebook, []) if notebook else others).append(f)
        graded = []
        for notebook, copies in sorted(claims.items()):
            copies.sort(key=lambda f: f.order, reverse=True)
            newest, older = copies[0], copies[1:]
            (home / f"{notebook}.ipynb").write_bytes(newest.data)
            why = "newest copy" if older else "course notebook"
            if PurePosixPath(newest.filename).name != f"{notebook}.ipynb":
                why += f" (handed in as {PurePosixPath(newest.filename).name})"
            result.placed.append((newest.member, f"{folder}/{notebook}.ipynb", why))
            graded.append(notebook)
            for old in older:
                keep = unmatched / folder
                keep.mkdir(parents=True, exist_ok=True)
                target = _free(keep, _safe_file(old.filename))
                target.write_bytes(old.data)
                result.unmatched.append(
                    (
                        old.member,
                        str(target.relative_to(out)),
                        f"older copy of {notebook} (the newest, {newest.member}, is graded)",
                    )
                )
        for f in others:
            target = _free(home, _safe_file(f.filename))
            target.write_bytes(f.data)
            why = "not a course notebook: `grade` lists it as a stray file"
            result.unmatched.append((f.member, str(target.relative_to(out)), why))
        result.students.append(
            {
                "folder": folder,
                "name": name,
                "lms": lms,
                "lms_id": student_id,
                "late": "yes" if any(f.late for f in files) else "",
                "notebooks": " ".join(graded),
            }
        )
    _write_roster(out / ROSTER, result.students)
    _write_report(out / REPORT, Path(export).name, lms, result)
    return result


def _write_roster(path: Path, students: list[dict[str, str]]) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, ["folder", "name", "lms", "lms_id", "late", "notebooks"])
        writer.writeheader()
        writer.writerows(students)


def read_roster(path: str | Path) -> dict[str, dict[str, str]]:
    """``students.csv`` as folder → row (written by :func:`collect`)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} not found: it is written by `python -m rlcourse collect` beside the "
            "student folders"
        )
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if rows and not {"folder", "lms", "lms_id"} <= set(rows[0]):
        raise ValueError(f"{path}: not a students.csv written by collect (columns {list(rows[0])})")
    return {row["folder"]: row for row in rows}


def _write_report(path: Path, export: str, lms: str, result: Collected) -> None:
    buf = io.StringIO()
    buf.write(f"# Collected {export} ({lms})\n\n")
    buf.write(f"{len(result.students)} student(s), {len(result.placed)} notebook(s) to grade, ")
    buf.write(f"{len(result.unmatched)} file(s) that did not fit.\n\n")
    buf.write("## Files that did not fit (kept, not graded as notebooks)\n\n")
    buf.write("| file in the export | kept as | why |\n|---|---|---|\n")
    for member, target, why in result.unmatched or [("(none)", "", "")]:
        buf.write(f"| `{member}` | `{target}` | {why} |\n")
    buf.write(
        "\n## Notebooks to grade\n\n| file in the export | graded as | note |\n|---|---|---|\n"
    )
    for member, target, why in result.placed:
        buf.write(f"| `{member}` | `{target}` | {why} |\n")
    late = [s["folder"] for s in result.students if s["late"]]
    if late:
        buf.write(f"\nMarked late by {lms.capitalize()}: {', '.join(late)}\n")
    path.write_text(buf.getvalue(), encoding="utf-8")


def configure(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``python -m rlcourse collect``."""
    parser.add_argument("export", type=Path, help="the LMS's download-all-submissions zip")
    parser.add_argument("--lms", required=True, choices=LMSES, help="which LMS made the zip")
    parser.add_argument("--out", type=Path, default=Path("submissions"), help="class folder")
    parser.add_argument("--course", type=Path, default=Path("course"), help="official notebooks")


def run(args: argparse.Namespace) -> int:
    """Entry point of ``python -m rlcourse collect``."""
    try:
        result = collect(args.export, args.lms, args.out, args.course)
    except (FileNotFoundError, FileExistsError, ValueError) as exc:
        print(f"collect: {exc}", file=sys.stderr)
        return 2
    print(
        f"{len(result.students)} student(s), {len(result.placed)} notebook(s) in {args.out}/; "
        f"roster {args.out / ROSTER}"
    )
    for member, target, why in result.unmatched:
        print(f"  did not fit: {member} -> {target or '(not copied)'}: {why}")
    print(f"report: {args.out / REPORT}")
    return 0
