"""A user's URDF or SDF staged before Drake parses it: every file Drake would open, checked and copied once.

Drake's parser aborts the process on some bad models (a joint whose lower limit is above its upper one), and it
and Meshcat read whatever a model names: a mesh "file" that is a link to ``/dev/zero`` until memory runs out, a
FIFO until someone writes to it.  A check of the paths followed by Drake's own open could be raced (a path
switched between the two).  So Drake is never given the user's files: :func:`stage_model` reads each file the
model names, once, through :func:`irb_drake.input_files.read_input_file` (a regular file, opened without
blocking, checked on the open file), copies it into a private folder, and hands Drake the copy, with every
reference rewritten to point into that folder.  What is staged:

* the model file (``.urdf`` or ``.sdf``), and every model an SDF ``<include>`` names (a file, or a model folder
  through its ``model.config``), to :data:`MAX_INCLUDE_DEPTH` levels;
* every mesh and texture they name: a URDF's ``<mesh filename>`` and ``<texture filename>``, an SDF's ``<uri>``
  and texture maps (``albedo_map``, ``drake:diffuse_map``, ...); an OBJ's ``mtllib`` files and their texture
  maps; a glTF's buffers and images;
* in every URI form Drake accepts: a path relative to the file that names it, an absolute path, ``file://``,
  and ``package://`` or ``model://`` of a package the user gave.

A reference to a missing file, or to a folder, points to no file in the staging folder (Drake says what it says
of a missing file); a reference to one of Drake's own packages, or to another scheme, is left to Drake.  Each
XML file is checked before Drake reads it: no document type declaration (so no entity expansion), finite
numbers in poses, axes and limits, ``lower <= upper`` and speed limits ``>= 0`` (which Drake aborts on), at most
:data:`MAX_LINKS` links and :data:`MAX_JOINTS` joints in all (Drake's memory grows with their square).  The
limits on sizes are :data:`MAX_MODEL_BYTES`, :data:`MAX_MESH_BYTES`, :data:`MAX_STAGED_FILES` and
:data:`MAX_STAGED_BYTES`.  Any problem is one :class:`~irb_drake.errors.InputError` naming ``robot.model``.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree

from irb_drake.errors import InputError, quote
from irb_drake.errors import quote_path as _quote_path
from irb_drake.input_files import read_input_file

#: The largest model file (URDF, SDF, ``model.config``) read [bytes].
MAX_MODEL_BYTES = 64 * 2**20
#: The largest mesh or texture file read [bytes].
MAX_MESH_BYTES = 256 * 2**20
#: The most files one model may stage, and their largest total size [bytes].
MAX_STAGED_FILES = 2000
MAX_STAGED_BYTES = 2**30
#: The deepest chain of SDF ``<include>``s.
MAX_INCLUDE_DEPTH = 16
#: The most links and joints of a model, all its files together.
MAX_LINKS = 1000
MAX_JOINTS = 1000
#: The model formats read.
MODEL_SUFFIXES = (".urdf", ".sdf")

_FIELD = "robot.model"
_SDF_TEXTURES = {
    "albedo_map",
    "normal_map",
    "roughness_map",
    "metalness_map",
    "emissive_map",
    "light_map",
    "ambient_occlusion_map",
    "environment_map",
    "diffuse_map",
}
_MTL_MAPS = re.compile(rb"^(\s*(?:map_\w+|bump|disp|decal|refl|norm)\s+)(.*?)\s*$", re.IGNORECASE)
_OBJ_MTLLIB = re.compile(rb"^(\s*mtllib\s+)(.*?)\s*$")
_SAFE = re.compile(r"[^A-Za-z0-9._-]")


def _local(tag) -> str:
    """An element's tag without its namespace (``{http://drake.mit.edu}diffuse_map`` is ``diffuse_map``)."""
    return tag.rsplit("}", 1)[-1] if isinstance(tag, str) else ""


def _safe_name(name: str) -> str:
    stem = _SAFE.sub("_", name)[-80:].lstrip(".")
    return stem or "file"


@dataclass
class StagedModel:
    """A model's files copied into a private folder: :attr:`path` is what Drake parses.  The folder is removed
    by :meth:`cleanup`, or when this object is collected; meshes are read from it when they are drawn, so it
    lives as long as the plant that was parsed from it."""

    path: Path
    _folder: tempfile.TemporaryDirectory = field(repr=False)

    def cleanup(self) -> None:
        self._folder.cleanup()

    def visual_urdf_text(self) -> str:
        """The staged URDF without its ``<collision>`` elements (drawing needs none, and a SceneGraph refuses the
        STL meshes many of them use); its references are absolute ``file://`` URIs, so the text parses alone."""
        root = ElementTree.fromstring(self.path.read_bytes())
        for link in root.iter("link"):
            for collision in link.findall("collision"):
                link.remove(collision)
        return ElementTree.tostring(root, encoding="unicode")


class _Stager:
    """One staging: the folder, the files staged so far (by their real path), and the counts against the limits."""

    def __init__(self, folder: Path, packages: Mapping[str, Path | str]):
        self.folder = folder
        self.packages = {name: Path(base) for name, base in packages.items()}
        self.staged: dict[tuple[str, str], Path] = {}  # (real path, where) -> staged path
        self.files = 0
        self.bytes = 0
        self.links = 0
        self.joints = 0
        self.missing = 0

    # -- where a reference points ---------------------------------------------------------------------------

    def resolve(self, reference: str, folder: Path) -> Path | None:
        """The file a reference names on this machine, or None where Drake resolves it (its own packages, other
        schemes)."""
        reference = reference.strip()
        parsed = urlparse(reference)
        if parsed.scheme in ("package", "model"):
            base = self.packages.get(parsed.netloc)
            return base / unquote(parsed.path).lstrip("/") if base is not None else None
        if parsed.scheme == "file":
            path = Path(unquote(parsed.path))
            return path if path.is_absolute() else folder / path
        if parsed.scheme and len(parsed.scheme) > 1:  # another scheme (a Windows drive letter is one character)
            return None
        path = Path(reference)
        return path if path.is_absolute() else folder / path

    def _missing(self, name: str) -> Path:
        self.missing += 1
        return self.folder / "missing" / f"{self.missing:04d}" / _safe_name(name)

    def _count_file(self) -> None:
        if self.files >= MAX_STAGED_FILES:
            raise InputError(_FIELD, f"names more than {MAX_STAGED_FILES} files")
        self.files += 1

    def _new_place(self, name: str) -> Path:
        self._count_file()
        place = self.folder / f"{self.files:04d}"
        place.mkdir()
        return place / _safe_name(name)

    def read(self, path: Path, limit: int, what: str) -> bytes:
        data = read_input_file(_FIELD, path, limit, what)
        self.bytes += len(data)
        if self.bytes > MAX_STAGED_BYTES:
            raise InputError(_FIELD, f"its files have more than {MAX_STAGED_BYTES} bytes in all")
        return data

    # -- meshes and textures --------------------------------------------------------------------------------

    def stage_file(self, reference: str, folder: Path) -> str | None:
        """The staged ``file://`` URI for a mesh or texture reference, or None to leave the reference as it is."""
        path = self.resolve(reference, folder)
        if path is None:
            return None
        return self._stage_data(path).as_uri()

    def _stage_data(self, path: Path, beside: Path | None = None) -> Path:
        """A mesh, texture or material file staged (once for each place), in a folder of its own or ``beside`` the
        staged file that names it, its own references rewritten; a missing file or a folder gives a path to no
        file."""
        if not os.path.lexists(path) or os.path.isdir(path):
            return self._missing(path.name)
        key = (os.path.realpath(path), str(beside))
        if key in self.staged:
            return self.staged[key]
        data = self.read(path, MAX_MESH_BYTES, "mesh" if beside is None else "file")
        if beside is None:
            target = self._new_place(path.name)
        else:
            self._count_file()
            target = beside / f"s{self.files:04d}_{_safe_name(path.name)}"
        self.staged[key] = target
        suffix = path.suffix.lower()
        if suffix == ".obj":
            data = self._rewrite_lines(data, _OBJ_MTLLIB, path.parent, target.parent)
        elif suffix == ".mtl":
            data = self._rewrite_lines(data, _MTL_MAPS, path.parent, target.parent)
        elif suffix == ".gltf":
            data = self._rewrite_gltf(data, path)
        target.write_bytes(data)
        return target

    def _rewrite_lines(self, data: bytes, pattern: re.Pattern, source: Path, place: Path) -> bytes:
        """An OBJ's ``mtllib`` lines, or an MTL's texture maps, pointed at their copies staged beside the staged
        file (Drake reads them relative to it, by a plain name)."""
        lines = data.split(b"\n")
        for i, line in enumerate(lines):
            match = pattern.match(line)
            words = match.group(2).split() if match is not None else []
            if not words:
                continue
            name = Path(words[-1].decode("utf-8", "replace"))  # a map's options come before its file
            staged = self._stage_data(name if name.is_absolute() else source / name, place)
            lines[i] = match.group(1) + b" ".join([*words[:-1], staged.name.encode()])  # type: ignore[union-attr]
        return b"\n".join(lines)

    def _rewrite_gltf(self, data: bytes, path: Path) -> bytes:
        try:
            document = json.loads(data)
        except (ValueError, RecursionError):
            raise InputError(_FIELD, f"mesh {_quote_path(path)} is not a glTF file (JSON)") from None
        if not isinstance(document, dict):
            raise InputError(_FIELD, f"mesh {_quote_path(path)} is not a glTF file (JSON)")
        for kind in ("buffers", "images"):
            for item in document.get(kind, []) if isinstance(document.get(kind), list) else []:
                uri = item.get("uri") if isinstance(item, dict) else None
                if isinstance(uri, str) and not uri.startswith("data:"):
                    target = self.resolve(unquote(uri), path.parent)
                    item["uri"] = self._stage_data(target).as_uri() if target is not None else uri
        return json.dumps(document).encode()

    # -- models ---------------------------------------------------------------------------------------------

    def stage_model(self, path: Path, depth: int, including: tuple[str, ...]) -> Path:
        """A URDF or SDF staged, its references rewritten; ``including`` holds the real paths that include it."""
        real = os.path.realpath(path)
        if real in including:
            raise InputError(_FIELD, f"{_quote_path(path)} includes itself")
        if depth > MAX_INCLUDE_DEPTH:
            raise InputError(_FIELD, f"includes models more than {MAX_INCLUDE_DEPTH} levels deep")
        if (real, "model") in self.staged:
            return self.staged[(real, "model")]
        if path.suffix.lower() not in MODEL_SUFFIXES:
            raise InputError(_FIELD, f"{_quote_path(path)}: only URDF (.urdf) and SDF (.sdf) models are read")
        data = self.read(path, MAX_MODEL_BYTES, "model")
        root, namespaces = parse_model_xml(data, path)
        self._count(root, path)
        check_model_numbers(root, quote(path.name))
        target = self._new_place(path.name)
        self.staged[(real, "model")] = target
        parents = {child: parent for parent in root.iter() for child in parent}
        for element in root.iter():
            tag = _local(element.tag)
            if tag in ("mesh", "texture") and "filename" in element.attrib:
                uri = self.stage_file(element.attrib["filename"], path.parent)
                if uri is not None:
                    element.set("filename", uri)
            elif tag in _SDF_TEXTURES and element.text and element.text.strip():
                uri = self.stage_file(element.text, path.parent)
                element.text = uri if uri is not None else element.text
            elif tag == "uri" and element.text and element.text.strip():
                included = element in parents and _local(parents[element].tag) == "include"
                element.text = self._stage_uri(element.text, path, depth, (*including, real), included)
        for prefix, uri in namespaces.items():
            if prefix:  # Drake reads a tag's prefix as written (``drake:``): the same prefixes written back
                ElementTree.register_namespace(prefix, uri)
        target.write_bytes(
            ElementTree.tostring(root, encoding="utf-8", xml_declaration=True, default_namespace=namespaces.get(""))
        )
        return target

    def _stage_uri(self, reference: str, path: Path, depth: int, including: tuple[str, ...], included: bool) -> str:
        """An SDF ``<uri>``'s new text: a mesh's staged copy, or an included model's, staged in turn."""
        if not included:
            uri = self.stage_file(reference, path.parent)
            return uri if uri is not None else reference
        model = self.resolve(reference, path.parent)
        if model is None:
            return reference
        if os.path.isdir(model):
            model = self._model_in_folder(model)
        if not os.path.lexists(model):
            return self._missing(model.name).as_uri()
        return self.stage_model(model, depth + 1, including).as_uri()

    def _model_in_folder(self, folder: Path) -> Path:
        """The model file a model folder's ``model.config`` names (its first ``<sdf>``)."""
        config = folder / "model.config"
        if not os.path.lexists(config):
            return self._missing(folder.name)
        root, _ = parse_model_xml(self.read(config, MAX_MODEL_BYTES, "model"), config)
        name = (root.findtext("sdf") or "").strip()
        if not name or Path(name).is_absolute() or ".." in Path(name).parts:
            raise InputError(_FIELD, f"{_quote_path(config)} names no model file in its folder")
        return folder / name

    def _count(self, root: ElementTree.Element, path: Path) -> None:
        self.links += sum(1 for e in root.iter() if _local(e.tag) == "link")
        self.joints += sum(1 for e in root.iter() if _local(e.tag) == "joint")
        if self.links > MAX_LINKS:
            raise InputError(_FIELD, f"{quote(path.name)}: more than {MAX_LINKS} links")
        if self.joints > MAX_JOINTS:
            raise InputError(_FIELD, f"{quote(path.name)}: more than {MAX_JOINTS} joints")


def parse_model_xml(data: bytes, path: Path) -> tuple[ElementTree.Element, dict[str, str]]:
    """The root element of a model's XML and the namespace prefixes it declares; an :class:`InputError` if it is
    not XML or declares a document type."""
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise InputError(_FIELD, f"{_quote_path(path)} declares a document type (DTD), which is not read")
    namespaces: dict[str, str] = {}
    try:
        events = ElementTree.iterparse(io.BytesIO(data), events=("start-ns",))
        for _, (prefix, uri) in events:
            namespaces[prefix] = uri
        root = events.root  # type: ignore[attr-defined]
    except ElementTree.ParseError as err:
        raise InputError(_FIELD, f"cannot parse {_quote_path(path)}: {err}") from None
    return root, namespaces


def _numbers(text: str | None) -> list[float] | None:
    try:
        return [float(x) for x in text.split()] if text is not None else None
    except ValueError:
        return None


def check_model_numbers(root: ElementTree.Element, where: str) -> None:
    """Refuse, in one line, non-finite poses, axes and limits, and the limits Drake aborts on."""
    for element in root.iter():
        tag = _local(element.tag)
        values = []
        if tag == "origin":
            values = [("xyz", element.attrib.get("xyz")), ("rpy", element.attrib.get("rpy"))]
        elif tag == "axis":
            values = [("xyz", element.attrib.get("xyz"))]
        elif tag in ("pose", "xyz") and element.text:
            values = [(tag, element.text)]
        for name, text in values:
            numbers = _numbers(text)
            if text is not None and (numbers is None or not all(math.isfinite(x) for x in numbers)):
                raise InputError(_FIELD, f"{where}: <{tag}> {name} {quote(text)} is not finite numbers")
    for joint in root.iter():
        if _local(joint.tag) != "joint":
            continue
        name = quote(joint.attrib.get("name", "?"))
        for limit in joint.iter("limit"):
            parts = {}
            for key in ("lower", "upper", "velocity", "effort"):
                text = limit.attrib.get(key, limit.findtext(key))
                if text is None:
                    continue
                numbers = _numbers(text)
                if numbers is None or len(numbers) != 1 or math.isnan(numbers[0]):
                    raise InputError(_FIELD, f"joint {name} of {where}: {key} limit {quote(text)} is not a number")
                parts[key] = numbers[0]
            lower, upper, velocity = parts.get("lower"), parts.get("upper"), parts.get("velocity")
            if lower is not None and upper is not None and lower > upper:
                raise InputError(_FIELD, f"joint {name} of {where}: lower limit {lower:g} above upper {upper:g}")
            if velocity is not None and velocity < 0:
                raise InputError(_FIELD, f"joint {name} of {where}: negative speed limit {velocity:g}")


def stage_model(path: Path, packages: Mapping[str, Path | str]) -> StagedModel:
    """The model at ``path`` and every file it names, checked and copied into a private folder (see the module's
    docstring); ``packages`` maps ``package://`` (and ``model://``) names to folders."""
    folder = tempfile.TemporaryDirectory(prefix="irb-drake-model-")
    try:
        stager = _Stager(Path(folder.name), packages)
        staged = stager.stage_model(Path(path), 0, ())
    except BaseException:
        folder.cleanup()
        raise
    return StagedModel(staged, folder)
