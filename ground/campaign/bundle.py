"""A campaign as bytes: its file and every file it names, to rebuild it on any worker.

Workers (local processes, or Dask workers on other machines) do not share the client's
working directory, and the loaded value types hold things that do not pickle. So the client
sends the *documents*: the campaign file, its scenario and mission files, and the vehicle,
gains and environment files it names (shipped defaults are not sent: every worker has the
package), laid out relative to their common folder. A worker writes them once into a folder
named by their digest and loads the campaign from there with the ordinary loader: the same
file contents, the same runs. The digest is also the campaign's identity for ``--resume``.
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ground.campaign.spec import Campaign, load_campaign


@dataclass(frozen=True, slots=True, kw_only=True)
class Bundle:
    """The campaign's files (relative path, content) and which of them is the campaign."""

    files: tuple[tuple[str, bytes], ...]
    campaign: str
    digest: str


def bundle_of(campaign: Campaign) -> Bundle:
    """The bundle of a loaded campaign (the files it read, relative to their common folder)."""
    paths = [p.resolve() for p in campaign.files]
    root = Path(os.path.commonpath([str(p.parent) for p in paths]))
    files = tuple(sorted((p.relative_to(root).as_posix(), p.read_bytes()) for p in paths))
    main = campaign.path.resolve().relative_to(root).as_posix()
    h = hashlib.sha256(main.encode())
    for name, data in files:
        h.update(b"\0" + name.encode() + b"\0" + hashlib.sha256(data).digest())
    return Bundle(files=files, campaign=main, digest=h.hexdigest())


def materialise(bundle: Bundle, *, folder: Path | None = None) -> Path:
    """Write the bundle under ``folder`` (default: the temp dir) once; the campaign's path.

    Files are written to a temporary name and renamed, so workers on one machine that
    materialise the same bundle at once never read a half-written file.
    """
    base = (folder or Path(tempfile.gettempdir())) / f"remus-campaign-{bundle.digest[:16]}"
    for name, data in bundle.files:
        path = base / name
        if path.exists() and path.read_bytes() == data:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)
    return base / bundle.campaign


@functools.lru_cache(maxsize=8)
def _load(path: str, digest: str) -> Campaign:
    return load_campaign(path)


def campaign_of(bundle: Bundle) -> Campaign:
    """The campaign of a bundle, loaded once per process (cached by digest)."""
    return _load(str(materialise(bundle)), bundle.digest)
