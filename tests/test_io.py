"""hoplib.io: Parquet round trip (reference: the written frame itself, read back with pyarrow directly) and
atomicity of writes (a failing write leaves no file and no temporary behind)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from hoplib.io import IOSchemaError, read_parquet, read_units, write_parquet


def _frame() -> pd.DataFrame:
    rng = np.random.default_rng(3)
    return pd.DataFrame({"t": np.linspace(0, 10, 7), "x": rng.normal(size=7), "label": list("abcdefg")})


def test_round_trip_values_metadata_units(tmp_path):
    """Values, run metadata (numpy types included) and units survive a write/read; pyarrow sees the units."""
    df = _frame()
    meta = {
        "mission": "M01",
        "seed": np.int64(3),
        "tf_h": np.float64(1.5),
        "p1": np.arange(3.0),
        "ok": np.bool_(1),
    }
    units = {"t": "s", "x": "km", "label": ""}
    p = write_parquet(df, tmp_path / "sub" / "a.parquet", meta, units)
    back, md = read_parquet(p)
    pd.testing.assert_frame_equal(back, df)
    assert md == {"mission": "M01", "seed": 3, "tf_h": 1.5, "p1": [0.0, 1.0, 2.0], "ok": True}
    assert read_units(p) == units
    schema = pq.read_schema(p)
    assert schema.field("x").metadata[b"unit"] == b"km"
    assert json.loads(schema.metadata[b"hoplib.metadata"])["mission"] == "M01"


def test_units_must_cover_columns(tmp_path):
    """A missing or stray unit is refused, naming the columns; nothing is written."""
    with pytest.raises(IOSchemaError, match=r"missing units for \['label'\]"):
        write_parquet(_frame(), tmp_path / "b.parquet", {}, {"t": "s", "x": "km"})
    with pytest.raises(IOSchemaError, match="absent columns"):
        write_parquet(_frame(), tmp_path / "b.parquet", {}, {"t": "s", "x": "km", "label": "", "y": "km"})
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_nothing_and_keeps_old_file(tmp_path, monkeypatch):
    """A writer failing midway leaves no partial file or temporary; a previous file stays intact."""
    import hoplib.io as hio

    p = tmp_path / "c.parquet"
    write_parquet(_frame(), p, {"v": 1}, {"t": "s", "x": "km", "label": ""})
    before = p.read_bytes()

    def broken(table, where, **kw):
        with open(where, "wb") as fh:
            fh.write(b"PAR1 partial")
        raise OSError("disk full")

    monkeypatch.setattr(hio.pq, "write_table", broken)
    with pytest.raises(OSError, match="disk full"):
        write_parquet(_frame(), p, {"v": 2}, {"t": "s", "x": "km", "label": ""})
    with pytest.raises(OSError):
        write_parquet(_frame(), tmp_path / "new.parquet", {}, {"t": "s", "x": "km", "label": ""})
    assert sorted(f.name for f in tmp_path.iterdir()) == ["c.parquet"]
    assert p.read_bytes() == before


def test_read_missing_file_is_clear(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such table"):
        read_parquet(tmp_path / "nope.parquet")
