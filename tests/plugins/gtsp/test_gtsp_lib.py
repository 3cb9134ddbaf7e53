"""GTSP-LIB reader/writer: shipped instances, every weight type and format, malformed files."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from gtsp_cases import random_instance

from propcover.core.errors import InputError
from propcover.plugins.gtsp import GTSPInstance, parse_gtsp, read_gtsp, write_gtsp

# ../shared beside the repository (as CI lays it out)
BENCH = Path(__file__).resolve().parents[3].parent / "shared" / "benchmarks" / "gtsplib"
needs_bench = pytest.mark.skipif(not BENCH.is_dir(), reason="GTSP-LIB benchmark folder not present")


@needs_bench
def test_39rat195():
    inst = read_gtsp(BENCH / "39rat195.gtsp")
    assert (inst.n_nodes, inst.n_sets, inst.name) == (195, 39, "39rat195")
    assert inst.cost[0, 1] == 14.0  # (3,12)-(17,12)
    assert inst.cost[0, 2] == 20.0  # (3,12)-(23,9): nint(20.22)
    assert set(np.flatnonzero(inst.set_of_node == 0) + 1) == {182, 194, 195}  # "1 182 194 195 -1"
    assert np.array_equal(inst.cost, inst.cost.T)


@needs_bench
def test_107si535():
    inst = read_gtsp(BENCH / "107si535.gtsp")
    assert (inst.n_nodes, inst.n_sets) == (535, 107)
    assert inst.cost[0, 1] == 280.0 and inst.cost[1, 0] == 280.0  # UPPER_DIAG_ROW row 1: "0 280 305 ..."
    assert inst.cost[0, 0] == 0.0 and inst.cost[0, 2] == 305.0
    assert inst.set_of_node[7] == 0 and inst.set_of_node[0] == 1  # "1 8 -1", "2 1 -1"
    assert np.array_equal(inst.cost, inst.cost.T)


def _coord_file(kind: str, xy: list[tuple[float, float]], sets: str = "1 1 2 -1\n2 3 -1\n") -> str:
    nodes = "".join(f"{i + 1} {x} {y}\n" for i, (x, y) in enumerate(xy))
    return (f"NAME : t\nTYPE : GTSP\nDIMENSION : {len(xy)}\nGTSP_SETS : 2\nEDGE_WEIGHT_TYPE : {kind}\n"
            f"NODE_COORD_SECTION\n{nodes}GTSP_SET_SECTION\n{sets}EOF\n")


def _geo_ref(a, b):
    """TSPLIB's GEO distance, written out with the math module (one pair)."""
    def rad(v):
        deg = int(v)
        return 3.141592 * (deg + 5.0 * (v - deg) / 3.0) / 180.0
    la, lo = rad(a[0]), rad(a[1])
    lb, lob = rad(b[0]), rad(b[1])
    q1, q2, q3 = math.cos(lo - lob), math.cos(la - lb), math.cos(la + lb)
    return int(6378.388 * math.acos(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)) + 1.0)


def test_coordinate_types():
    xy = [(0.0, 0.0), (3.0, 4.4), (10.5, -2.0)]
    d = math.hypot(3.0, 4.4)  # 5.325
    c = parse_gtsp(_coord_file("EUC_2D", xy)).cost
    assert c[0, 1] == 5.0 and c[1, 0] == 5.0
    assert parse_gtsp(_coord_file("CEIL_2D", xy)).cost[0, 1] == 6.0
    assert parse_gtsp(_coord_file("MAN_2D", xy)).cost[0, 1] == 7.0  # nint(7.4)
    r = d / math.sqrt(10.0)  # 1.684 → nint 2 ≥ r → 2
    assert parse_gtsp(_coord_file("ATT", xy)).cost[0, 1] == 2.0
    r2 = math.hypot(10.5, -2.0) / math.sqrt(10.0)  # 3.38 → nint 3 < r → 4
    assert r2 > 3 and parse_gtsp(_coord_file("ATT", xy)).cost[0, 2] == 4.0
    geo = [(0.0, 0.0), (0.0, 1.0), (48.5, 11.35)]  # 1° of longitude on the equator ≈ 111.3 km → 112
    g = parse_gtsp(_coord_file("GEO", geo)).cost
    assert g[0, 1] == 112.0 == _geo_ref(geo[0], geo[1])
    assert g[0, 2] == _geo_ref(geo[0], geo[2]) and g[1, 2] == _geo_ref(geo[1], geo[2])


FULL = np.array([[0, 1, 2, 3], [1, 0, 4, 5], [2, 4, 0, 6], [3, 5, 6, 0]], dtype=float)


def _explicit_file(fmt: str, weights: str, dim: int = 4, sets: str = "1 1 2 -1\n2 3 -1\n3 4 -1\n",
                   eof: bool = True) -> str:
    return (f"NAME : e\nTYPE : GTSP\nDIMENSION : {dim}\nGTSP_SETS : 3\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
            f"EDGE_WEIGHT_FORMAT : {fmt}\nEDGE_WEIGHT_SECTION\n{weights}GTSP_SET_SECTION\n{sets}"
            + ("EOF\n" if eof else ""))


@pytest.mark.parametrize("fmt,weights", [
    ("FULL_MATRIX", "0 1 2 3\n1 0 4 5\n2 4 0 6\n3 5 6 0\n"),
    ("UPPER_ROW", "1 2 3\n4 5\n6\n"),
    ("LOWER_ROW", "1\n2 4\n3 5 6\n"),
    ("UPPER_DIAG_ROW", "0 1 2 3\n0 4 5\n0 6\n0\n"),
    ("LOWER_DIAG_ROW", "0\n1 0\n2 4 0\n3 5 6 0\n"),
    ("UPPER_ROW", "1 2 3 4 5 6\n"),  # the line breaks do not matter
])
def test_explicit_formats(fmt, weights):
    inst = parse_gtsp(_explicit_file(fmt, weights))
    assert np.array_equal(inst.cost, FULL)
    assert inst.set_of_node.tolist() == [0, 0, 1, 2]


def test_full_matrix_keeps_asymmetry():
    inst = parse_gtsp(_explicit_file("FULL_MATRIX", "0 1 2 3\n9 0 4 5\n2 4 0 6\n3 5 7 0\n"))
    assert inst.cost[1, 0] == 9 and inst.cost[0, 1] == 1 and inst.cost[3, 2] == 7


def _line_of(exc: pytest.ExceptionInfo) -> int:
    m = re.search(r":(\d+): ", str(exc.value))
    assert m, str(exc.value)
    return int(m.group(1))


@pytest.mark.parametrize("text,line,words", [
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n"), 9, "too few weights"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6 7\n"), 10, "too many weights"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 x5\n6\n"), 9, "bad number 'x5'"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 2 -1\n2 3 -1\n3 -1\n"), 14, "is empty"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 -1\n2 3 -1\n3 4 -1\n"), 11, "node 2 is in no set"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 2 -1\n2 3 2 -1\n3 4 -1\n"), 13, "node 2 is in two sets"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 2 -1\n2 3\n3 4 -1\n"), 13, "no -1 terminator"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 2 -1\n2 3 -1\n3 4\n"), 14, "no -1 terminator"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", eof=False), 14, "missing EOF"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 2 -1\n2 3 -1\n3 9 -1\n"), 14, "node 9, not in 1..4"),
    (_explicit_file("UPPER_ROW", "1 2 3\n4 5\n6\n", sets="1 1 2 -1\n2 3 4 -1\n"), 11, "2 sets given"),
    (_explicit_file("SPIRAL", "1 2 3\n4 5\n6\n"), 6, "EDGE_WEIGHT_FORMAT"),
    (_coord_file("EUC_2D", [(0, 0), (1, 1), (2, 2)]).replace("2 1 1", "2 1 one"), 8, "bad number 'one'"),
    (_coord_file("EUC_2D", [(0, 0), (1, 1), (2, 2)]).replace("3 2 2\n", ""), 6, "2 of 3 nodes"),
    (_coord_file("EUC_3D", [(0, 0), (1, 1), (2, 2)]), 5, "not supported"),
])
def test_malformed_files_name_the_line(text, line, words):
    with pytest.raises(InputError) as exc:
        parse_gtsp(text, "bad.gtsp")
    assert words in str(exc.value)
    assert str(exc.value).startswith("bad.gtsp:")
    assert _line_of(exc) == line, str(exc.value)


def test_unreadable_file(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        read_gtsp(tmp_path / "missing.gtsp")


def test_write_read_round_trip(tmp_path):
    inst = random_instance(3, 6, forbid=0.1)
    p = write_gtsp(inst, tmp_path / "x.gtsp")
    back = read_gtsp(p)
    assert np.array_equal(back.set_of_node, inst.set_of_node)
    text = p.read_text()
    scale = float(re.search(r"scale = ([0-9.e+-]+)", text).group(1))
    offset = float(re.search(r"offset = ([0-9.e+-]+)", text).group(1))
    forb = int(re.search(r"q = (\d+) is a forbidden edge", text).group(1))
    inter = inst.set_of_node[:, None] != inst.set_of_node[None, :]
    fin = inter & np.isfinite(inst.cost)
    assert np.allclose(offset + back.cost[fin] / scale, inst.cost[fin], atol=0.5 / scale)
    assert (back.cost[inter & ~np.isfinite(inst.cost)] == forb).all()
    assert back.cost[fin].max() * (inst.n_sets + 1) < forb  # any finite tour costs less than one forbidden edge


def test_write_open_path_adds_the_dummy(tmp_path):
    inst = random_instance(4, 5, open_path=True)
    back = read_gtsp(write_gtsp(inst, tmp_path / "p.gtsp"))
    assert (back.n_nodes, back.n_sets) == (inst.n_nodes + 1, inst.n_sets + 1)
    assert (back.cost[-1, :] == 0).all() and (back.cost[:, -1] == 0).all()
    assert "dummy" in back.comment
