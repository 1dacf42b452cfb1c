"""The replay page's WebGL library: three.js from the npm registry's ``three`` package,
pinned and checksummed, kept in a local cache (never in the repository).

``python -m deltaquad.viz.assets`` (run by scripts/setup.sh) fetches the pinned tarball
with the ordinary npm client (``npm pack``, which checks the registry's integrity
hash), checks it against the pinned SHA-512 below, and extracts the two ES-module files
the page inlines (``build/three.module.js``, which imports ``./three.core.js``) into the
cache, checking each against its pinned SHA-256. :func:`three_sources` returns them at
export time and refuses files that do not match; an export that finds them missing
fetches them first (an installed wheel has no setup step).

Cache: ``$DELTAQUAD_CACHE`` if set; else ``build/cache`` in a source checkout; else
``~/.cache/deltaquad``.
"""

from __future__ import annotations

import base64
import hashlib
import os
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path

THREE_VERSION = "0.187.0"
#: npm's integrity string for three-0.187.0.tgz (registry metadata, dist.integrity).
THREE_INTEGRITY = "sha512-Qiu7R+Cmh8CstZsY1uJOSWnVlfo7ZtNLV7mF8Jltk3LB3AtDu9cRZlcnRKkAk8Y4z6KKw35z7Y7Urd7jWY8etA=="
#: SHA-256 of the files the page inlines, from that tarball.
THREE_FILES = {
    "three.module.js": "104f56145899722094556490d787aae0617cc2fc3382f31df02d724ea1aee341",
    "three.core.js": "613e370f76638fdef83926642bf256dc9615684922de1ce1f63a8583e5d78578",
}


class AssetError(RuntimeError):
    """The pinned three.js files are missing or do not match their checksums."""


def cache_dir() -> Path:
    env = os.environ.get("DELTAQUAD_CACHE")
    if env:
        return Path(env)
    repo = Path(__file__).resolve().parents[3]
    if (repo / "pyproject.toml").is_file() and (repo / "src" / "deltaquad").is_dir():
        return repo / "build" / "cache"
    return Path.home() / ".cache" / "deltaquad"


def three_dir() -> Path:
    return cache_dir() / "npm" / f"three-{THREE_VERSION}"


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _check_tarball(path: Path) -> None:
    algo, _, want = THREE_INTEGRITY.partition("-")
    got = base64.b64encode(hashlib.new(algo, path.read_bytes()).digest()).decode()
    if got != want:
        raise AssetError(f"{path}: {algo} {got} does not match the pinned integrity {THREE_INTEGRITY}")


def fetch(verbose: bool = True) -> Path:
    """Fetch, check and extract the pinned three.js files into the cache (idempotent)."""
    dest = three_dir()
    try:
        three_sources()
        if verbose:
            print(f"assets: three {THREE_VERSION} present and checked in {dest}")
        return dest
    except AssetError:
        pass
    npm = shutil.which("npm")
    if npm is None:
        raise AssetError("npm is not on PATH: install Node.js/npm (Debian: apt-get install npm) to fetch three.js")
    tgz_dir = cache_dir() / "npm"
    tgz_dir.mkdir(parents=True, exist_ok=True)
    tgz = tgz_dir / f"three-{THREE_VERSION}.tgz"
    if not tgz.is_file():
        if verbose:
            print(f"assets: fetching three@{THREE_VERSION} with npm pack into {tgz_dir}", flush=True)
        r = subprocess.run([npm, "pack", f"three@{THREE_VERSION}", "--pack-destination", str(tgz_dir), "--silent"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0 or not tgz.is_file():
            raise AssetError(f"npm pack three@{THREE_VERSION} failed (exit {r.returncode}): {r.stderr.strip()[-500:]}")
    _check_tarball(tgz)
    dest.mkdir(parents=True, exist_ok=True)
    with tarfile.open(tgz, "r:gz") as tf:
        for name in THREE_FILES:
            member = tf.getmember(f"package/build/{name}")
            data = tf.extractfile(member).read()
            (dest / name).write_bytes(data)
        lic = tf.extractfile(tf.getmember("package/LICENSE")).read()
        (dest / "LICENSE").write_bytes(lic)
    three_sources()
    if verbose:
        print(f"assets: three {THREE_VERSION} checked (sha512 tarball, sha256 files) in {dest}")
    return dest


def three_sources() -> dict[str, str]:
    """The inlined files' text, each checked against its pinned SHA-256."""
    d = three_dir()
    out = {}
    for name, want in THREE_FILES.items():
        p = d / name
        if not p.is_file():
            raise AssetError(f"{p} is missing: run `python -m deltaquad.viz.assets` (scripts/setup.sh does)")
        data = p.read_bytes()
        if _sha256(data) != want:
            raise AssetError(f"{p}: sha256 {_sha256(data)} does not match the pinned {want}")
        out[name] = data.decode("utf-8")
    return out


def three_notice() -> str:
    """The licence notice that goes with the inlined copy (three.js is MIT-licensed)."""
    lic = three_dir() / "LICENSE"
    text = lic.read_text().strip() if lic.is_file() else "The MIT License, Copyright 2010-2026 three.js authors"
    return f"three.js {THREE_VERSION} (npm package 'three'), inlined below (gzip + base64). {text}"


def main() -> int:
    try:
        fetch()
    except (AssetError, OSError) as e:
        print(f"assets: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
