"""The shipped catalogue (top-level ``materials/``) and the TOML form of entries.

Catalogue layout: one ``<name>.toml`` per material (fields of the model, flat) and
``contacts.toml`` holding ``[[contact]]`` tables.  The same TOML reader accepts a
user's file for ``granular materials add``: either one flat material, or several
``[[material]]`` tables (the form ``granular materials export`` writes).
"""

from __future__ import annotations

import hashlib
import logging
import tomllib
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable

from ..errors import MaterialError
from ..paths import MATERIALS_DIR
from .contacts import ContactPair, parse_contact
from .models import Material, parse_material

__all__ = [
    "CONTACTS_FILE",
    "load_catalogue",
    "shipped_materials",
    "shipped_contacts",
    "shipped_material",
    "catalogue_fingerprint",
    "parse_toml",
    "materials_from_document",
    "material_to_dict",
    "to_toml",
]

log = logging.getLogger(__name__)

CONTACTS_FILE = "contacts.toml"


def parse_toml(text: str, where: str) -> dict[str, Any]:
    """Parse TOML text; a syntax error becomes ``MaterialError`` naming ``where`` and the line."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MaterialError(f"{where}: not valid TOML ({exc})") from None


def materials_from_document(doc: dict[str, Any], where: str) -> list[Material]:
    """The materials of one parsed document: a flat entry, or a ``[[material]]`` array."""
    if "material" in doc:
        entries = doc["material"]
        if not isinstance(entries, list) or not entries:
            raise MaterialError(f"{where}: 'material' must be a non-empty array of tables ([[material]])")
        out = []
        for i, entry in enumerate(entries):
            try:
                out.append(parse_material(entry))
            except MaterialError as exc:
                raise MaterialError(f"{where}, entry {i + 1}: {exc}") from None
        seen = {}
        for i, m in enumerate(out):
            if m.name.casefold() in seen:
                j = seen[m.name.casefold()]
                raise MaterialError(f"{where}: entries {j + 1} ({out[j].name!r}) and {i + 1} ({m.name!r}) have the "
                                    "same name (names ignore case); valid: one entry per name")
            seen[m.name.casefold()] = i
        return out
    doc = {k: v for k, v in doc.items() if k not in {"contact", "schema_version", "exported_by"}}
    if not doc:
        raise MaterialError(f"{where}: no material in the file (expected name, model and its parameters)")
    try:
        return [parse_material(doc)]
    except MaterialError as exc:
        raise MaterialError(f"{where}: {exc}") from None


def load_catalogue(folder: Path = MATERIALS_DIR) -> tuple[tuple[Material, ...], tuple[ContactPair, ...]]:
    """Read every shipped entry of ``folder``: (materials sorted by name, contact pairs).

    Raises ``MaterialError`` for a bad entry or two entries with one name (case-insensitive).
    """
    folder = Path(folder)
    materials: dict[str, Material] = {}
    for path in sorted(folder.glob("*.toml")):
        if path.name == CONTACTS_FILE:
            continue
        for m in materials_from_document(parse_toml(path.read_text("utf-8"), str(path)), str(path)):
            key = m.name.casefold()
            if key in materials:
                raise MaterialError(f"{path}: material {m.name!r} is already defined in the catalogue")
            if not m.sourced:
                log.warning("shipped material %r (%s) has no source", m.name, path.name)
            materials[key] = m
    contacts: list[ContactPair] = []
    cpath = folder / CONTACTS_FILE
    if cpath.exists():
        doc = parse_toml(cpath.read_text("utf-8"), str(cpath))
        for i, entry in enumerate(doc.get("contact", [])):
            try:
                contacts.append(parse_contact(entry))
            except MaterialError as exc:
                raise MaterialError(f"{cpath}, contact {i + 1}: {exc}") from None
    return tuple(materials[k] for k in sorted(materials)), tuple(contacts)


def catalogue_fingerprint(folder: Path = MATERIALS_DIR) -> str:
    """SHA-256 over the catalogue files (names and bytes): the database reseeds when it changes."""
    h = hashlib.sha256()
    for path in sorted(Path(folder).glob("*.toml")):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


@lru_cache(maxsize=4)
def _cached(folder: str, fingerprint: str):
    return load_catalogue(Path(folder))


def _current(folder: Path = MATERIALS_DIR):
    return _cached(str(folder), catalogue_fingerprint(folder))


def shipped_materials() -> tuple[Material, ...]:
    """The shipped materials (no database involved), sorted by name."""
    return _current()[0]


def shipped_contacts() -> tuple[ContactPair, ...]:
    """The shipped contact-pair table (no database involved)."""
    return _current()[1]


def shipped_material(name: str) -> Material:
    """One shipped material by name (case-insensitive), without touching any database."""
    for m in shipped_materials():
        if m.name.casefold() == str(name).strip().casefold():
            return m
    valid = ", ".join(m.name for m in shipped_materials())
    raise MaterialError(f"unknown shipped material {name!r}; valid: {valid}")


def material_to_dict(material: Material) -> dict[str, Any]:
    """The entry as a plain dict, as written in TOML/JSON (``None`` fields and empty notes left out).

    Order for people: name, model, the parameters, then the rest.
    """
    data = material.model_dump(mode="json", exclude_none=True)
    first = ["name", "model", *material.PARAMETERS]
    out = {k: data[k] for k in first if k in data}
    out.update((k, v) for k, v in data.items() if k not in out and v != "")
    return out


def to_toml(materials: Iterable[Material], contacts: Iterable[ContactPair] = (), header: str = "") -> str:
    """A TOML document with ``[[material]]`` (and ``[[contact]]``) tables; ``add`` reads it back."""
    import tomli_w

    doc: dict[str, Any] = {"material": [material_to_dict(m) for m in materials]}
    cs = [c.model_dump(mode="json", exclude_none=True) for c in contacts]
    if cs:
        doc["contact"] = cs
    if not doc["material"]:
        del doc["material"]
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    return comment + tomli_w.dumps(doc)
