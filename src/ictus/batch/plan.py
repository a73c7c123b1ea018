"""Read and check a batch PLAN (CSV or TOML) before anything runs; every problem is reported with its line.

A row's options are parsed by the real ictus command's own parser (the click command behind ``ictus learn``,
``ictus conduct`` …, handed in by the CLI), so a batch accepts exactly what the command accepts, today and after
the command gains options. Paths in a PLAN are relative to the PLAN's own folder.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import re
import shlex
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ictus.batch.kinds import BENCHMARK_OPTIONS, KINDS, Kind
from ictus.errors import ParameterError

COLUMNS = ("kind", "input", "options", "gesture", "reference")
REQUIRED = ("kind", "input", "options")
MAX_JOBS = 100_000  # a PLAN is a list of jobs a person wrote or generated; beyond this it is a mistake
HASH_CHARS = 16  # of the SHA-256 in a job folder's name: 64 bits, no collision in any archive
_CHUNK = 1 << 20


class PlanError(ParameterError):
    """A PLAN with problems; ``problems`` lists ``(line, message)`` in file order."""

    def __init__(self, path: Path, problems: list[tuple[int, str]]) -> None:
        self.path = path
        self.problems = problems
        n = len(problems)
        lines = "\n".join(f"  {path.name}:{line}: {message}" for line, message in problems)
        super().__init__(f"{path}: {n} problem{'s' * (n != 1)} in the PLAN, nothing was run:\n{lines}")


@dataclass(frozen=True)
class Job:
    """One checked job of a PLAN.

    Attributes
    ----------
    line : int
        The PLAN line it came from (a benchmark row gives one job per cell, all with the row's line).
    kind : str
    label : str
        What the summary shows as its input (the path as written, or the benchmark cell).
    options : str
        The options as written.
    key : str
        SHA-256 of the kind, the content of every input file and the parsed option values.
    spec : dict
        What the worker needs to run it (JSON-ready): command arguments with absolute input paths, etc.
    duplicate_of : int or None
        The line of an earlier job with the same key (run once, reported for both).
    """

    line: int
    kind: str
    label: str
    options: str
    key: str
    spec: dict[str, Any]
    gesture: str = ""
    reference: str = ""
    duplicate_of: int | None = None

    @property
    def folder(self) -> str:
        """The job's folder name under ``DIR/jobs``: kind and hash."""
        return f"{self.kind}-{self.key[:HASH_CHARS]}"


@dataclass
class _Context:
    path: Path
    commands: Mapping[str, Any]
    app_ref: str
    problems: list[tuple[int, str]] = field(default_factory=list)
    hashes: dict[str, str] = field(default_factory=dict)

    def problem(self, line: int, message: str) -> None:
        self.problems.append((line, message))


# -- reading the file ----------------------------------------------------------------------------------------
def read_rows(path: Path) -> list[tuple[int, dict[str, Any]]]:
    """``(line, row)`` pairs of a CSV or TOML PLAN; raises :class:`PlanError` when the file cannot be read."""
    if not path.is_file():
        raise ParameterError(
            f"PLAN {path}: " + ("is a folder; give a file" if path.is_dir() else "no such file")
        )
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".toml"):
        raise ParameterError(f"PLAN {path} must be a .csv or .toml file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise PlanError(path, [(1, f"not UTF-8 text ({exc.reason} at byte {exc.start})")]) from None
    return _csv_rows(path, text) if suffix == ".csv" else _toml_rows(path, text)


def _csv_rows(path: Path, text: str) -> list[tuple[int, dict[str, Any]]]:
    lines = text.splitlines()
    start = next(
        (i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")), None
    )
    if start is None:
        raise PlanError(path, [(1, "the PLAN is empty; it needs a header line kind,input,options")])
    reader = csv.reader(lines[start:], strict=True)
    try:
        header = [h.strip().lower() for h in next(reader)]
    except csv.Error as exc:
        raise PlanError(path, [(start + 1, f"malformed CSV ({exc})")]) from None
    problems = []
    missing = [c for c in REQUIRED if c not in header]
    unknown = [h for h in header if h not in COLUMNS]
    if missing:
        problems.append(
            (start + 1, f"the header lacks column(s) {', '.join(missing)}; columns: {', '.join(COLUMNS)}")
        )
    if unknown:
        problems.append(
            (start + 1, f"unknown column(s) {', '.join(map(repr, unknown))}; columns: {', '.join(COLUMNS)}")
        )
    if len(set(header)) != len(header):
        problems.append((start + 1, "a column is named twice in the header"))
    if problems:
        raise PlanError(path, problems)
    rows = []
    while True:
        line = start + reader.line_num + 1
        try:
            values = next(reader)
        except StopIteration:
            break
        except csv.Error as exc:
            problems.append((line, f"malformed CSV ({exc})"))
            break
        if not any(v.strip() for v in values) or values[0].lstrip().startswith("#"):
            continue
        if len(values) > len(header):
            problems.append(
                (
                    line,
                    f"{len(values)} fields but the header has {len(header)}; quote options that hold commas",
                )
            )
            continue
        rows.append((line, dict(zip(header, [v.strip() for v in values], strict=False))))
    if problems:
        raise PlanError(path, problems)
    return rows


_TABLE = re.compile(r"^\s*\[\[\s*job\s*\]\]")


def _toml_rows(path: Path, text: str) -> list[tuple[int, dict[str, Any]]]:
    import tomllib

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"line (\d+)", str(exc))
        raise PlanError(path, [(int(match.group(1)) if match else 1, f"malformed TOML ({exc})")]) from None
    unknown = [k for k in doc if k != "job"]
    jobs = doc.get("job", [])
    if unknown or not isinstance(jobs, list):
        raise PlanError(
            path, [(1, "a TOML PLAN holds only [[job]] tables (kind, input, options, gesture, reference)")]
        )
    starts = [i + 1 for i, line in enumerate(text.splitlines()) if _TABLE.match(line)]
    rows = []
    for i, job in enumerate(jobs):
        line = starts[i] if i < len(starts) else 1
        if not isinstance(job, dict):
            raise PlanError(path, [(line, "each [[job]] must be a table")])
        rows.append((line, job))
    return rows


# -- checking the rows ---------------------------------------------------------------------------------------
def read_plan(path: str | os.PathLike, *, commands: Mapping[str, Any], app_ref: str) -> list[Job]:
    """Read a PLAN and check every row; raise :class:`PlanError` listing every problem, or return the jobs.

    Parameters
    ----------
    path : path-like
        The PLAN, ``.csv`` (columns ``kind,input,options[,gesture][,reference]``) or ``.toml`` (``[[job]]``
        tables with the same keys; ``options`` a string or a list of arguments).
    commands : mapping
        ``name → click command`` of the ictus CLI (``typer.main.get_command(app).commands``): their parsers
        check the options.
    app_ref : str
        ``"module:attribute"`` of the typer app, by which a worker finds the same command to run.

    Returns
    -------
    list of Job
        In PLAN order (a benchmark row expands into its cells); a job equal to an earlier one has
        ``duplicate_of`` set.
    """
    path = Path(path)
    ctx = _Context(path=path, commands=commands, app_ref=app_ref)
    jobs: list[Job] = []
    for line, row in read_rows(path):
        jobs.extend(_check_row(ctx, line, row))
        if len(jobs) > MAX_JOBS:
            ctx.problem(line, f"the PLAN expands to more than {MAX_JOBS} jobs; split it")
            break
    if ctx.problems:
        raise PlanError(path, ctx.problems)
    if not jobs:
        raise PlanError(path, [(1, "the PLAN lists no jobs")])
    first: dict[str, int] = {}
    out = []
    for job in jobs:
        if job.key in first:
            job = Job(**{**job.__dict__, "duplicate_of": first[job.key]})
        else:
            first[job.key] = job.line
        out.append(job)
    return out


def _text(ctx: _Context, line: int, row: dict[str, Any], name: str) -> str:
    value = row.get(name, "")
    if value is None:
        return ""
    if name == "options" and isinstance(value, list) and all(isinstance(v, str) for v in value):
        return shlex.join(value)
    if not isinstance(value, str):
        ctx.problem(line, f"{name} must be a string, got {value!r}")
        return ""
    return value.strip()


def _check_row(ctx: _Context, line: int, row: dict[str, Any]) -> list[Job]:
    unknown = [k for k in row if k not in COLUMNS]
    if unknown:
        ctx.problem(line, f"unknown key(s) {', '.join(map(repr, unknown))}; keys: {', '.join(COLUMNS)}")
        return []
    name = _text(ctx, line, row, "kind").lower()
    kind = KINDS.get(name)
    if kind is None:
        shown = repr(name) if name else "missing"
        ctx.problem(line, f"kind {shown} is not one of {', '.join(KINDS)}")
        return []
    options = _text(ctx, line, row, "options")
    try:
        tokens = shlex.split(options)
    except ValueError as exc:
        ctx.problem(line, f"options {options!r}: {exc}")
        return []
    for token in tokens:
        if token.split("=", 1)[0] in ("--out", "-o"):
            ctx.problem(
                line, "options must not set --out: every job writes into its own folder under --out DIR"
            )
            return []
        if token in ("--help", "-h"):
            ctx.problem(line, f"options must not ask for {token}")
            return []
    gesture, reference = _text(ctx, line, row, "gesture"), _text(ctx, line, row, "reference")
    if gesture and not kind.takes_gesture:
        ctx.problem(line, f"a {kind.name} job takes no gesture; leave the gesture column empty")
    if reference and not kind.takes_reference:
        ctx.problem(line, f"a {kind.name} job takes no reference; leave the reference column empty")
    if kind.name == "benchmark":
        return _benchmark_jobs(ctx, line, row, tokens, options)
    return _command_job(ctx, line, kind, _text(ctx, line, row, "input"), tokens, options, gesture, reference)


def _existing(ctx: _Context, line: int, what: str, value: str) -> Path | None:
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = ctx.path.parent / path
    if not path.exists():
        ctx.problem(line, f"{what} {value}: no such file (relative paths are read from the PLAN's folder)")
        return None
    return path.resolve()


def _command_job(
    ctx: _Context,
    line: int,
    kind: Kind,
    source: str,
    tokens: list[str],
    options: str,
    gesture: str,
    reference: str,
) -> list[Job]:
    n_problems = len(ctx.problems)
    if not source:
        ctx.problem(line, f"a {kind.name} job needs an input")
        return []
    source_path = _existing(ctx, line, "input", source)
    if gesture and any(t.split("=", 1)[0] in ("--gesture", "-g") for t in tokens):
        ctx.problem(line, "give the gesture in the gesture column or in the options, not both")
    gesture_path = _existing(ctx, line, "gesture", gesture) if gesture else None
    reference_path = _existing(ctx, line, "reference", reference) if reference else None
    if source_path is None or len(ctx.problems) > n_problems:
        return []
    argv = [str(source_path), *tokens]
    if gesture_path is not None:
        argv += ["--gesture", str(gesture_path)]
    argv += ["--out", kind.output]  # the placeholder the worker replaces with the job's own folder
    command = ctx.commands[kind.command]
    parsed = _parse(ctx, line, kind.command, command, argv)
    if parsed is None:
        return []
    argv, outputs = _rewrite_paths(ctx, line, kind, command, parsed, argv)
    if len(ctx.problems) > n_problems:
        return []
    parsed = _parse(ctx, line, kind.command, command, argv)  # again, with absolute paths
    if parsed is None:
        return []
    values = {}
    for name, value in parsed.params.items():
        if name == "out":
            continue
        values[name] = _canonical(ctx, value, output=name in kind.outputs)
    if reference_path is not None:
        values["__reference__"] = _content_hash(ctx, reference_path)
    key = _key(kind.name, values)
    spec = {
        "kind": kind.name,
        "app": ctx.app_ref,
        "command": kind.command,
        "args": argv,
        "outputs": outputs,
        "reference": str(reference_path) if reference_path is not None else None,
    }
    return [Job(line, kind.name, source, options, key, spec, gesture=gesture, reference=reference)]


def _parse(ctx: _Context, line: int, name: str, command: Any, argv: list[str]) -> Any | None:
    try:
        return command.make_context(f"ictus {name}", list(argv), resilient_parsing=False)
    except Exception as exc:  # click's usage errors (typer vendors click or re-exports it)
        fmt = getattr(exc, "format_message", None)
        if not callable(fmt):
            raise
        ctx.problem(line, f"{name} options: {' '.join(str(fmt()).split())}")
        return None


def _options_of(command: Any) -> dict[str, Any]:
    table = {}
    for param in command.params:
        for opt in (*getattr(param, "opts", ()), *getattr(param, "secondary_opts", ())):
            if opt.startswith("-"):
                table[opt] = param
    return table


def _is_path(value: Any) -> bool:
    if isinstance(value, list | tuple):
        return any(isinstance(v, os.PathLike) for v in value)
    return isinstance(value, os.PathLike)


def _rewrite_paths(
    ctx: _Context, line: int, kind: Kind, command: Any, parsed: Any, argv: list[str]
) -> tuple[list[str], dict[str, str]]:
    """Absolute input paths in ``argv``; output options (and ``--out``) become slots the worker fills in.

    Which values are paths is read from the parsed values themselves (the command declares them as paths),
    so an input option a command gains later is found, hashed and resolved like the others.
    """
    table = _options_of(command)
    argv = list(argv)
    outputs: dict[str, str] = {}
    i = 1  # argv[0] is the input, already absolute
    while i < len(argv):
        token = argv[i]
        if token == "--":
            break
        inline = token.startswith("--") and "=" in token
        opt = token.split("=", 1)[0] if inline else token
        param = table.get(opt)
        if param is None or getattr(param, "is_flag", False) or getattr(param, "count", False):
            i += 1
            continue
        nargs = 1 if inline else max(1, int(getattr(param, "nargs", 1) or 1))
        slots = [i] if inline else list(range(i + 1, min(i + 1 + nargs, len(argv))))
        name = param.name
        if name == "out":
            outputs[str(slots[0])] = kind.output
        elif _is_path(parsed.params.get(name)):
            for slot in slots:
                value = argv[slot].split("=", 1)[1] if inline else argv[slot]
                if name in kind.outputs:
                    if not value or Path(value).name != value or value in (".", ".."):
                        ctx.problem(
                            line,
                            f"{opt} must be a bare name (it is written inside the job's folder), got {value!r}",
                        )
                        continue
                    outputs[str(slot)] = value
                else:
                    resolved = _existing(ctx, line, opt, value)
                    if resolved is not None:
                        argv[slot] = f"{opt}={resolved}" if inline else str(resolved)
        i = (slots[-1] + 1) if slots else i + 1
    return argv, outputs


def _canonical(ctx: _Context, value: Any, *, output: bool) -> Any:
    if isinstance(value, list | tuple):
        return [_canonical(ctx, v, output=output) for v in value]
    if isinstance(value, os.PathLike):
        return Path(value).name if output else _content_hash(ctx, Path(value))
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return str(value)


def _content_hash(ctx: _Context, path: Path) -> str:
    """``sha256:…`` of a file's bytes (of a folder: of its files' relative names and hashes)."""
    key = str(path)
    if key not in ctx.hashes:
        if path.is_dir():
            digest = hashlib.sha256()
            for item in sorted(p for p in path.rglob("*") if p.is_file()):
                digest.update(f"{item.relative_to(path).as_posix()}\0{_content_hash(ctx, item)}\0".encode())
            ctx.hashes[key] = "sha256:" + digest.hexdigest()
        else:
            digest = hashlib.sha256()
            with open(path, "rb") as fh:
                while chunk := fh.read(_CHUNK):
                    digest.update(chunk)
            ctx.hashes[key] = "sha256:" + digest.hexdigest()
    return ctx.hashes[key]


def _key(kind: str, values: dict[str, Any]) -> str:
    from ictus import __version__

    doc = {"kind": kind, "ictus": __version__, "values": values}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, allow_nan=True).encode()).hexdigest()


# -- benchmark rows ------------------------------------------------------------------------------------------
def _int_list(text: str) -> list[int]:
    return [int(v) for v in str(text).replace(" ", "").split(",") if v]


def _benchmark_jobs(
    ctx: _Context, line: int, row: dict[str, Any], tokens: list[str], options: str
) -> list[Job]:
    from ictus.compare.run import _check_list, benchmark_config, check_methods

    if _text(ctx, line, row, "input"):
        ctx.problem(line, "a benchmark job simulates its takes and takes no input; leave the input empty")
        return []
    parsed = _parse(ctx, line, "benchmark", ctx.commands["benchmark"], tokens)
    if parsed is None:
        return []
    for param in ctx.commands["benchmark"].params:
        source = parsed.get_parameter_source(param.name)
        if param.name not in BENCHMARK_OPTIONS and getattr(source, "name", "DEFAULT") != "DEFAULT":
            opt = next(iter(getattr(param, "opts", [param.name])))
            ctx.problem(
                line,
                f"benchmark option {opt} is not for a batch: give {', '.join('--' + o for o in BENCHMARK_OPTIONS)}",
            )
            return []
    p = parsed.params
    try:
        models = _check_list(_int_list(p["models"]), "--models", range(1, 8))
        subjects = _check_list(_int_list(p["subjects"]), "--subjects", range(1, 1000))
        seeds = _check_list([p["seeds"]], "--seeds", range(1, MAX_JOBS + 1))[0]
        methods = check_methods([m for m in str(p["methods"]).replace(" ", "").split(",") if m])
    except ValueError as exc:
        ctx.problem(line, f"benchmark options: {str(exc).split(chr(10))[0]}")
        return []
    if len(models) * len(subjects) * seeds > MAX_JOBS:
        ctx.problem(line, f"the benchmark row has more than {MAX_JOBS} cells; use fewer seeds")
        return []
    threads = p["threads"] or None
    realism = None if p["warp"] is None else {"warp": p["warp"]}
    settings = {"n_bars": p["bars"], "methods": methods, "realism": realism, "threads": threads}
    config = benchmark_config(models=models, subjects=subjects, seeds=seeds, **settings)
    jobs = []
    for model in models:
        for subject in subjects:
            for seed in range(seeds):
                cell = {"model": model, "subject": subject, "seed": seed}
                spec = {"kind": "benchmark", "cell": cell, "settings": settings, "config": config}
                key = _key("benchmark", {"cell": cell, "settings": settings})
                label = f"model {model} subject {subject} seed {seed}"
                jobs.append(Job(line, "benchmark", label, options, key, spec))
    return jobs
