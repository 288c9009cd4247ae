"""Parquet results written in chunks, atomically, with resume.

While a sweep runs, each finished chunk is one Parquet file in ``OUT.parts/``,
written to a temporary name and renamed into place (``os.replace`` is atomic),
so an interruption leaves only whole chunks. ``OUT.parts/manifest.json`` holds
the spec's fingerprint. Running the same sweep again reads the run indices
already present and computes only the missing ones. When every run is present
the parts are merged (one row per run, sorted by run index, duplicates
impossible by construction and dropped if ever present) into ``OUT``, again
through a temporary file and a rename, and the parts folder is removed. The
fingerprint is kept in the Parquet metadata, so a finished ``OUT`` is recognised
too.
"""
import json
import os
import shutil
import uuid

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

META_KEY = b"railslip.sweep"


class StoreError(ValueError):
    """The output belongs to another sweep (or cannot be used)."""


def _atomic_write_table(table, path):
    folder = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(folder, f".{os.path.basename(path)}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        pq.write_table(table, tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _atomic_write_text(text, path):
    tmp = f"{path}.{uuid.uuid4().hex[:8]}.tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


class ChunkStore:
    """Results of one sweep at ``out`` (a ``.parquet`` path).

    Parameters
    ----------
    out : str
        Final Parquet file.
    fingerprint : str
        The spec's fingerprint (:attr:`railslip.sweep.spec.SweepPlan.fingerprint`).
    total : int
        Number of runs of the sweep.
    meta : dict
        Extra JSON-ready provenance stored with the results (the spec).
    overwrite : bool
        Discard results of another sweep at ``out`` instead of refusing.
    """

    def __init__(self, out, fingerprint, total, meta=None, overwrite=False):
        self.out = str(out)
        self.parts = self.out + ".parts"
        self.fingerprint = fingerprint
        self.total = int(total)
        self.meta = dict(meta or {})
        self._check(overwrite)

    # ------------------------------------------------------------ state
    def _final_fingerprint(self):
        try:
            md = pq.read_schema(self.out).metadata or {}
        except (OSError, pa.ArrowInvalid):
            return None
        try:
            return json.loads(md[META_KEY])["fingerprint"]
        except (KeyError, ValueError):
            return None

    def _check(self, overwrite):
        if os.path.exists(self.out):
            if self._final_fingerprint() != self.fingerprint:
                if not overwrite:
                    raise StoreError(f"{self.out} holds results of a different sweep (or is "
                                     "not a sweep result); choose another --out or pass "
                                     "--overwrite")
                os.remove(self.out)
        manifest = os.path.join(self.parts, "manifest.json")
        if os.path.isdir(self.parts):
            try:
                with open(manifest) as fh:
                    found = json.load(fh).get("fingerprint")
            except (OSError, ValueError):
                found = None
            if found != self.fingerprint:
                if not overwrite:
                    raise StoreError(f"{self.parts}/ holds partial results of a different "
                                     "sweep; choose another --out or pass --overwrite")
                shutil.rmtree(self.parts)

    def done(self):
        """Set of run indices already stored."""
        if os.path.exists(self.out):
            return set(pq.read_table(self.out, columns=["run"]).column("run").to_pylist())
        out = set()
        for path in self._part_files():
            out.update(pq.read_table(path, columns=["run"]).column("run").to_pylist())
        return out

    def _part_files(self):
        if not os.path.isdir(self.parts):
            return []
        return sorted(os.path.join(self.parts, f) for f in os.listdir(self.parts)
                      if f.startswith("part-") and f.endswith(".parquet"))

    @property
    def complete(self):
        return os.path.exists(self.out)

    # ------------------------------------------------------------ writing
    def write(self, df):
        """Store one finished chunk atomically."""
        if not len(df):
            return
        if not os.path.isdir(self.parts):
            os.makedirs(self.parts, exist_ok=True)
            _atomic_write_text(json.dumps({"fingerprint": self.fingerprint,
                                           "total": self.total, **self.meta}, default=str),
                               os.path.join(self.parts, "manifest.json"))
        first = int(df["run"].min())
        name = f"part-{first:09d}-{uuid.uuid4().hex[:8]}.parquet"
        table = pa.Table.from_pandas(df.reset_index(drop=True), preserve_index=False)
        _atomic_write_table(table, os.path.join(self.parts, name))

    def finalize(self):
        """Merge the parts into ``out`` once every run is present; returns the table."""
        if os.path.exists(self.out):  # finished earlier (parts left only by a kill)
            shutil.rmtree(self.parts, ignore_errors=True)
            return self.read()
        frames = [pd.read_parquet(p) for p in self._part_files()]
        df = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
        df = df.drop_duplicates("run").sort_values("run").reset_index(drop=True)
        missing = self.total - len(df)
        if missing:
            raise StoreError(f"{missing} of {self.total} runs are missing; run the sweep again")
        table = pa.Table.from_pandas(df, preserve_index=False)
        md = dict(table.schema.metadata or {})
        md[META_KEY] = json.dumps({"fingerprint": self.fingerprint, **self.meta},
                                  default=str).encode()
        _atomic_write_table(table.replace_schema_metadata(md), self.out)
        shutil.rmtree(self.parts, ignore_errors=True)
        return df

    def read(self):
        """The finished results as a DataFrame."""
        return pd.read_parquet(self.out)
