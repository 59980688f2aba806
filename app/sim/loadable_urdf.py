"""A URDF as PyBullet loads it: a copy whose mesh references are absolute paths to files PyBullet reads, and
whose held joints are fixed.

PyBullet 3.2.7 reads .obj, .stl and .dae meshes (a .dae with its ``<unit>`` scale, which trimesh would drop);
any other extension (.glb, .gltf, .ply, .off) fails the whole URDF ("invalid mesh filename extension").
Those are converted to .obj with trimesh. A mesh that cannot be read is dropped, with one warning: a link
left without visuals is drawn by PyBullet from its collision shapes; a dropped collision mesh is simply gone.
Held joints become fixed at 0, so the physics cannot move them (left free, a held wrist drifted past its
limit under the fingers' reaction torques); their child links keep their names and frames, so the link
and joint indices, and the kinematics, are the solver's.

The copy and the converted meshes live under ``HANDRETARGET_CACHE_DIR`` (default ``~/.handretarget/cache``),
never beside the user's files, keyed by the URDF's path and text, the held joints and the mesh files' sizes
and modification times: a second load converts nothing.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import logging
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from handretarget.errors import ConfigError, StorageError
from handretarget.robot.urdf import resolve_mesh

log = logging.getLogger(__name__)

CACHE_ENV = "HANDRETARGET_CACHE_DIR"
DEFAULT_CACHE_DIR = Path("~/.handretarget/cache")
PYBULLET_READS = frozenset({".obj", ".stl", ".dae"})  # checked on this build; the others are converted
_FORMAT = "1"  # part of every cache key: change it when what is written changes, so old entries are not reused
_HELD_JOINT_PARTS = ("axis", "limit", "mimic", "dynamics", "safety_controller", "calibration")
_warned: set[tuple[Path, str]] = set()  # each problem is told once per process, however often the hand is loaded


@dataclass(frozen=True)
class LoadableUrdf:
    path: Path  # the copy for PyBullet, in the cache
    problems: tuple[str, ...]  # one line per mesh file that was dropped, with why


@dataclass(frozen=True)
class _MeshUse:
    mesh: ET.Element  # the <mesh> element
    owner: ET.Element  # the <visual> or <collision> holding it
    link: ET.Element
    role: str  # "visual" or "collision"
    filename: str  # as the URDF writes it
    source: Path | None  # the file it resolves to; None when there is none


def cache_dir() -> Path:
    """Where converted meshes and URDF copies are kept: ``HANDRETARGET_CACHE_DIR``, else the default; a folder
    of the system's temporary one, with one warning, where that cannot be written (a read-only home)."""
    wanted = Path(os.environ.get(CACHE_ENV) or DEFAULT_CACHE_DIR).expanduser()
    try:
        wanted.mkdir(parents=True, exist_ok=True)
        if os.access(wanted, os.W_OK):
            return wanted
    except OSError:
        pass
    fallback = Path(tempfile.gettempdir()) / f"handretarget-cache-{os.getuid()}"
    if (wanted, "unwritable") not in _warned:
        _warned.add((wanted, "unwritable"))
        log.warning("%s %s cannot be written: URDF copies and converted meshes go to %s (set %s to a writable "
                    "folder to keep them)", CACHE_ENV, wanted, fallback, CACHE_ENV)  # fmt: skip
    return fallback


def _digest(*parts: object) -> str:
    return hashlib.sha256("\0".join(str(p) for p in (_FORMAT, *parts)).encode()).hexdigest()[:20]


def _trimesh_version() -> str:
    """Part of a converted mesh's key: another trimesh (or a reader it gained) may read what this one could not."""
    versions = []
    for package in ("trimesh", "pycollada"):
        try:
            versions.append(importlib.metadata.version(package))
        except importlib.metadata.PackageNotFoundError:
            versions.append("-")
    return "/".join(versions)


def _stamp(path: Path) -> str:
    st = path.stat()
    return f"{path.resolve()}:{st.st_size}:{st.st_mtime_ns}"


def _write_atomically(path: Path, data: str) -> None:
    """Write through a temporary file and a rename, so that a concurrent reader sees all of it or nothing."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(data)
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would keep a cache shared by several users from them
        os.replace(tmp, path)
    except OSError as exc:
        raise StorageError(
            f"{CACHE_ENV}: cannot write {str(path)!r} ({exc.strerror or exc}); set {CACHE_ENV} to a writable "
            f"folder (default {DEFAULT_CACHE_DIR})"
        ) from exc


def _parse(urdf: Path) -> ET.Element:
    if not urdf.is_file():
        raise ConfigError(f"urdf: no such file {str(urdf)!r}")
    try:
        return ET.parse(urdf).getroot()
    except ET.ParseError as exc:
        raise ConfigError(f"urdf {str(urdf)!r} could not be read: {exc}") from exc


def _mesh_uses(robot: ET.Element, urdf: Path) -> list[_MeshUse]:
    uses = []
    for link in robot.findall("link"):
        for role in ("visual", "collision"):
            for owner in link.findall(role):
                for mesh in owner.iter("mesh"):
                    filename = mesh.attrib.get("filename", "")
                    uses.append(_MeshUse(mesh, owner, link, role, filename, resolve_mesh(urdf, filename)))
    return uses


def _not_a_mesh(source: Path) -> str:
    """Why ``source`` is plainly no mesh (empty, a Git LFS pointer), or ''."""
    with open(source, "rb") as f:
        head = f.read(64)
    if not head:
        return "an empty file"
    if head.startswith(b"version https://git-lfs"):
        return "a Git LFS pointer, not the mesh (fetch it with git lfs pull)"
    return ""


def _read_mesh(source: Path):
    """(trimesh's mesh of ``source``, '') or (None, why it has no triangles to give)."""
    import trimesh  # only when a mesh has to be converted: slow to import

    if why := _not_a_mesh(source):
        return None, why
    try:
        mesh = trimesh.load(source, force="mesh")
    except Exception as exc:  # trimesh raises anything at all on a bad file
        return None, f"trimesh cannot read it ({type(exc).__name__}: {exc})"
    if len(getattr(mesh, "faces", ())) == 0:
        return None, "no triangles in it"
    return mesh, ""


def _prepared_mesh(source: Path) -> tuple[Path | None, str]:
    """(the file PyBullet is to read for ``source``, '') or (None, why there is none), from the cache where
    this version of the file was converted before: a file PyBullet reads is taken as it is unless it is plainly
    no mesh (PyBullet may read what trimesh would refuse), any other is converted to .obj."""
    if source.suffix.lower() in PYBULLET_READS:
        why = _not_a_mesh(source)
        return (None, why) if why else (source, "")
    stem = cache_dir() / "meshes" / f"{source.stem}-{_digest(_stamp(source), _trimesh_version())}"
    error, converted = stem.with_suffix(".error"), stem.with_suffix(".obj")
    if error.is_file():
        return None, error.read_text(encoding="utf-8")
    if converted.is_file():
        return converted, ""
    mesh, why = _read_mesh(source)
    if mesh is None:
        _write_atomically(error, why)
        return None, why
    import trimesh

    _write_atomically(converted, trimesh.exchange.obj.export_obj(mesh, include_color=False, include_texture=False))
    return converted, ""


def _warn_once(urdf: Path, problems: Sequence[str]) -> None:
    for line in problems:
        if (urdf, line) not in _warned:
            _warned.add((urdf, line))
            log.warning("%s: %s", urdf, line)


def _prepare(uses: Sequence[_MeshUse]) -> list[str]:
    """Point each found mesh at the file PyBullet is to read, or drop its visual or collision element:
    one line per dropped file."""
    dropped: dict[str, tuple[str, list[str]]] = {}
    for use in uses:
        if use.source is None:
            continue
        target, why = _prepared_mesh(use.source)
        if target is not None:
            use.mesh.set("filename", str(target))
            continue
        if use.owner in list(use.link):
            use.link.remove(use.owner)
        name = use.link.attrib.get("name", "?")
        dropped.setdefault(use.filename, (why, []))[1].append(f"link {name!r}'s {use.role}")
    return [f"mesh {filename!r}: {why}; dropped: {', '.join(where)}" for filename, (why, where) in dropped.items()]


def _hold(robot: ET.Element, urdf: Path, held: Sequence[str]) -> None:
    """Make the held joints fixed where they stand at 0: the joint's origin is the child's frame."""
    joints = {name: e for e in robot.findall("joint") if (name := e.get("name")) is not None}
    unknown = [name for name in held if name not in joints]
    if unknown:
        raise ConfigError(f"held: {unknown} are not joints of {urdf}; its joints: {sorted(joints)}")
    for name in held:
        joint = joints[name]
        joint.set("type", "fixed")
        for part in [e for e in joint if e.tag in _HELD_JOINT_PARTS]:
            joint.remove(part)


def _absolute_textures(robot: ET.Element, urdf: Path) -> None:
    """Texture files, like meshes, are named relative to the URDF, which the copy is not beside."""
    for texture in robot.iter("texture"):
        found = resolve_mesh(urdf, texture.attrib.get("filename", ""))
        if found is not None:
            texture.set("filename", str(found))


def loadable_urdf(urdf: str | Path, held: Sequence[str] = ()) -> LoadableUrdf:
    """The copy of ``urdf`` that PyBullet is to load, with ``held`` joints fixed (written on the first call,
    from the cache after it); each dropped mesh is warned about once. ConfigError naming the missing mesh files,
    or held joints the URDF does not have."""
    path = Path(urdf).resolve()
    robot = _parse(path)
    uses = _mesh_uses(robot, path)
    missing = list(dict.fromkeys(u.filename for u in uses if u.source is None))
    if missing:
        raise ConfigError(
            f"urdf {str(urdf)!r}: {len(missing)} mesh file(s) not found, e.g. {missing[:3]} (resolved against "
            f"{path.parent}; package://PKG/… also under a PKG folder beside or above it)"
        )
    found = sorted({_stamp(u.source) for u in uses if u.source is not None})
    key = _digest(path, hashlib.sha256(path.read_bytes()).hexdigest(), sorted(held), _trimesh_version(), *found)
    copy = cache_dir() / "urdf" / f"{path.stem}-{key}.urdf"
    report = copy.with_suffix(".json")
    cached = json.loads(report.read_text(encoding="utf-8")) if copy.is_file() and report.is_file() else None
    if cached is not None and all(Path(f).is_file() for f in cached.get("meshes", ())):
        problems = tuple(cached["problems"])
    else:  # first load, or a converted mesh of the copy's was removed from the cache since
        _hold(robot, path, held)
        problems = tuple(_prepare(uses))
        _absolute_textures(robot, path)
        meshes = sorted({u.mesh.attrib["filename"] for u in uses if u.owner in list(u.link)})
        _write_atomically(report, json.dumps({"urdf": str(path), "held": list(held), "problems": problems,
                                              "meshes": meshes}))  # fmt: skip
        _write_atomically(copy, ET.tostring(robot, encoding="unicode"))
    _warn_once(path, problems)
    return LoadableUrdf(copy, problems)


def mesh_problems(urdf: str | Path, held: Sequence[str] = ()) -> list[str]:
    """One line per mesh that keeps PyBullet from loading ``urdf`` as the author meant: files not found, and
    files that cannot be read or converted (dropped when the hand is loaded), found as ``SimHand`` finds them.
    ConfigError where the URDF is not XML or ``held`` names a joint it lacks."""
    path = Path(urdf).resolve()
    robot = _parse(path)
    uses = _mesh_uses(robot, path)
    missing = list(dict.fromkeys(u.filename for u in uses if u.source is None))
    if not missing:
        return list(loadable_urdf(path, held).problems)
    return [f"mesh {name!r}: not found (resolved against {path.parent}; package://PKG/… also under a PKG folder "
            "beside or above it)" for name in missing] + _prepare(uses)  # fmt: skip
