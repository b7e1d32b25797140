"""A user's URDF or SDF read as text before Drake parses it: what Drake would stop on, refused in one line.

Drake's parser aborts the process on some bad models (a joint whose lower
limit is above its upper one, a negative speed limit) and would read a mesh
"file" that is a link to ``/dev/zero`` until memory runs out.  So, before a
model is parsed, :func:`check_model_file` reads its XML (refusing document
type declarations, hence entity expansion) and checks:

* every joint's position limits (``lower <= upper``) and speed limit (``>= 0``);
* every mesh it names that is a local file (relative, absolute, ``file://``,
  or ``package://`` of a package given in ``packages``): a regular file of at
  most :data:`MAX_MESH_BYTES`.

:func:`visual_urdf_text` gives the URDF without its ``<collision>`` elements,
with its local mesh paths made absolute, so that the text parses like the file.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator, Mapping
from pathlib import Path
from urllib.parse import unquote, urlparse
from xml.etree import ElementTree

from irb_drake.errors import InputError, quote

#: The largest mesh file a model may name [bytes].
MAX_MESH_BYTES = 256 * 2**20
#: The largest model file read [bytes].
MAX_MODEL_BYTES = 64 * 2**20


def read_model_xml(path: Path) -> ElementTree.Element:
    """The root element of the URDF or SDF at ``path``; an :class:`InputError` naming ``robot.model`` if it is
    not a regular file, too large, not XML, or declares a document type."""
    try:
        info = os.stat(path)
    except OSError as err:
        raise InputError("robot.model", f"cannot read {quote(str(path))}: {err.strerror or err}") from None
    if not stat.S_ISREG(info.st_mode):
        raise InputError("robot.model", f"{quote(str(path))} is not a regular file")
    if info.st_size > MAX_MODEL_BYTES:
        raise InputError("robot.model", f"{quote(str(path))} has {info.st_size} bytes, more than {MAX_MODEL_BYTES}")
    data = Path(path).read_bytes()
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise InputError("robot.model", f"{quote(str(path))} declares a document type (DTD), which is not read")
    try:
        return ElementTree.fromstring(data)
    except ElementTree.ParseError as err:
        raise InputError("robot.model", f"cannot parse {quote(str(path))}: {err}") from None


def _local_file(reference: str, folder: Path, packages: Mapping[str, Path | str]) -> Path | None:
    """The file a mesh reference names on this machine, or None where Drake resolves it (another package)."""
    reference = reference.strip()
    parsed = urlparse(reference)
    if parsed.scheme == "package":
        base = packages.get(parsed.netloc)
        return Path(base) / unquote(parsed.path).lstrip("/") if base is not None else None
    if parsed.scheme == "file":
        return Path(unquote(parsed.path))
    if parsed.scheme and len(parsed.scheme) > 1:  # another scheme (a Windows drive letter is one character)
        return None
    path = Path(reference)
    return path if path.is_absolute() else folder / path


def _mesh_references(root: ElementTree.Element) -> Iterator[ElementTree.Element]:
    """The elements that hold a mesh's file: a URDF's ``<mesh filename=...>``, an SDF's ``<mesh><uri>``."""
    for mesh in root.iter("mesh"):
        if "filename" in mesh.attrib:
            yield mesh
        uri = mesh.find("uri")
        if uri is not None:
            yield uri


def _reference(element: ElementTree.Element) -> str:
    return element.attrib.get("filename", element.text or "")


def _number(text: str | None) -> float | None:
    try:
        return float(text) if text is not None else None
    except ValueError:
        return None


def _check_joint_limits(root: ElementTree.Element, where: str) -> None:
    for joint in root.iter("joint"):
        name = quote(joint.attrib.get("name", "?"))
        for limit in joint.iter("limit"):
            lower = _number(limit.attrib.get("lower", limit.findtext("lower")))
            upper = _number(limit.attrib.get("upper", limit.findtext("upper")))
            velocity = _number(limit.attrib.get("velocity", limit.findtext("velocity")))
            if lower is not None and upper is not None and lower > upper:
                raise InputError("robot.model", f"joint {name} of {where}: lower limit {lower:g} above upper {upper:g}")
            if velocity is not None and velocity < 0:
                raise InputError("robot.model", f"joint {name} of {where}: negative speed limit {velocity:g}")


def check_model_file(path: Path, packages: Mapping[str, Path | str]) -> None:
    """Refuse, in one line, a model that Drake would abort on or that names a mesh that is no regular file."""
    root = read_model_xml(path)
    _check_joint_limits(root, quote(path.name))
    for element in _mesh_references(root):
        mesh = _local_file(_reference(element), path.parent, packages)
        if mesh is None:
            continue
        try:
            info = os.stat(mesh)  # follows links: what a link points to is what would be read
        except OSError:
            continue  # a missing mesh: Drake's parser says so
        if not stat.S_ISREG(info.st_mode):
            raise InputError("robot.model", f"mesh {quote(str(mesh))} is not a regular file")
        if info.st_size > MAX_MESH_BYTES:
            raise InputError("robot.model", f"mesh {quote(str(mesh))} has {info.st_size} bytes, "
                             f"more than {MAX_MESH_BYTES}")  # fmt: skip


def visual_urdf_text(path: Path) -> str:
    """The URDF at ``path`` without its ``<collision>`` elements, its local mesh paths made ``file://`` URIs
    (text has no folder for relative paths to be relative to)."""
    root = read_model_xml(path)
    for link in root.iter("link"):
        for collision in link.findall("collision"):
            link.remove(collision)
    for element in _mesh_references(root):
        mesh = _local_file(_reference(element), path.parent, {})  # None: package:// and other schemes stay
        if mesh is None:
            continue
        uri = Path(os.path.abspath(mesh)).as_uri()
        if "filename" in element.attrib:
            element.set("filename", uri)
        else:
            element.text = uri
    return ElementTree.tostring(root, encoding="unicode")
