"""The manifest, ``DIR/study.json``: the :class:`~irb_drake.montecarlo.study_spec.StudySpec` that names the study
and the provenance; a study is resumed only into a folder whose manifest is the same study, so chunks of different
studies never mix."""

from __future__ import annotations

import json
import secrets
from pathlib import Path

from irb_drake.errors import InputError, quote
from irb_drake.io.outputs import Writer, text_writer, write_file
from irb_drake.montecarlo.provenance import provenance
from irb_drake.montecarlo.study_spec import SCHEMA_VERSION, StudySpec

MANIFEST = "study.json"


class StudyGone(InputError):
    """The study folder no longer holds the study a chunk was computed for (its client stopped, and the folder was
    removed or holds another study now): the chunk is not written there."""

    def __init__(self, out_dir: Path):
        super().__init__("--out", f"{quote(str(out_dir))} no longer holds the study this chunk was computed for")


def read_study_id(out_dir: Path) -> str:
    """The token that names this one study folder's study (``study_id`` of its manifest; '' in older ones)."""
    try:
        record = json.loads((Path(out_dir) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise StudyGone(Path(out_dir)) from None
    return record.get("study_id", "") if isinstance(record, dict) else ""


def manifest_writer(spec: StudySpec, made_by: dict | None = None, study_id: str | None = None) -> Writer:
    """The writer of ``study.json``: the study, the token of this study folder's study (new where not given:
    :func:`read_study_id`) and its provenance."""
    record = {
        **spec.to_json(),
        "study_id": study_id or secrets.token_hex(8),
        "provenance": provenance() if made_by is None else made_by,
    }
    return text_writer(json.dumps(record, indent=2) + "\n")


def write_manifest(out_dir: Path, spec: StudySpec) -> Path:
    return write_file(Path(out_dir) / MANIFEST, manifest_writer(spec))


def read_manifest_record(out_dir: Path) -> dict:
    """``study.json`` as written (the study and its provenance); an input error where it is not a manifest."""
    path = Path(out_dir) / MANIFEST
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a study manifest: {err}") from None
    version = data.get("schema_version") if isinstance(data, dict) else None
    if version != SCHEMA_VERSION:
        raise InputError("--resume", f"{quote(str(path))} is of dataset version {quote(version)}, not {SCHEMA_VERSION}")
    return data


def read_manifest(out_dir: Path) -> StudySpec:
    path = Path(out_dir) / MANIFEST
    data = dict(read_manifest_record(out_dir))
    data.pop("provenance", None)
    data.pop("study_id", None)
    try:
        return StudySpec.from_json(data)
    except (TypeError, KeyError, ValueError, InputError) as err:
        raise InputError("--resume", f"{quote(str(path))} is not a study manifest: {err}") from None
