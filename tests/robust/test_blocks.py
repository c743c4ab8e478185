"""Tests of the uncertainty block structures (MATLAB ``blk`` convention)."""

import numpy as np
import pytest

from muarc.robust.blocks import (
    BlockStructure,
    BlockStructureError,
    ComplexFullBlock,
    ComplexScalarBlock,
    RealScalarBlock,
)


def test_from_matlab_kinds_and_roundtrip():
    bs = BlockStructure.from_matlab([[1, 1], [2, 3], [3, 0], [-2, 0]])
    assert bs.blocks == (
        ComplexFullBlock(1, 1),
        ComplexFullBlock(2, 3),
        ComplexScalarBlock(3),
        RealScalarBlock(2),
    )
    np.testing.assert_array_equal(bs.to_matlab(), [[1, 1], [2, 3], [3, 0], [-2, 0]])
    # Δ is (Σr)×(Σc), M is (Σc)×(Σr)
    assert bs.delta_shape == (1 + 2 + 3 + 2, 1 + 3 + 3 + 2)
    assert bs.m_shape == (9, 8)
    assert bs.has_real and not bs.all_real and bs.has_repeated_scalar


def test_numpy_input_and_passthrough():
    bs = BlockStructure.from_matlab(np.array([[1, 1], [2, 2]]))
    assert BlockStructure.from_matlab(bs) is bs
    assert bs.out_slices == (slice(0, 1), slice(1, 3))
    np.testing.assert_array_equal(bs.out_index, [0, 1, 1])
    assert BlockStructure.from_matlab([2, 1]).blocks == (ComplexFullBlock(2, 1),)


def test_nonsquare_slices():
    bs = BlockStructure.from_matlab([[2, 1], [1, 3]])
    assert bs.m_shape == (4, 3)
    assert bs.out_slices == (slice(0, 1), slice(1, 4))
    assert bs.in_slices == (slice(0, 2), slice(2, 3))


def test_assemble_delta_and_membership():
    bs = BlockStructure.from_matlab([[2, 1], [2, 0], [-1, 0]])
    full = np.array([[1.0], [2.0j]])
    d = bs.assemble_delta([full, np.array(0.5j), np.array(-0.3)])
    assert d.shape == bs.delta_shape == (5, 4)
    np.testing.assert_allclose(d[0:2, 0:1], full)
    np.testing.assert_allclose(d[2:4, 1:3], 0.5j * np.eye(2))
    assert d[4, 3] == -0.3
    assert bs.is_member(d)
    bad = d.copy()
    bad[4, 3] = 0.3j  # real block made complex
    assert not bs.is_member(bad)
    bad = d.copy()
    bad[0, 3] = 1.0  # off-block entry
    assert not bs.is_member(bad)


def test_assemble_delta_batched():
    bs = BlockStructure.from_matlab([[1, 0], [1, 2]])
    parts = [np.arange(3.0), np.ones((3, 1, 2))]
    d = bs.assemble_delta(parts)
    assert d.shape == (3, 2, 3)
    np.testing.assert_allclose(d[:, 0, 0], np.arange(3.0))


@pytest.mark.parametrize(
    ("blk", "match"),
    [
        ([], "empty"),
        ([[0, 0]], "zero-size"),
        ([[1, -1]], "negative column"),
        ([[0, 2]], "r >= 1"),
        ([[-1, 2]], "r >= 1"),
        ([[1, 1, 1]], "pair"),
        ([[1.5, 1]], "integer"),
        ([["a", 1]], "integer"),
        ([[True, 1]], "integer"),
        (np.zeros((2, 3)), "shape"),
        ("11", "list"),
        ([3], "pair"),
    ],
)
def test_bad_blk(blk, match):
    with pytest.raises(BlockStructureError, match=match):
        BlockStructure.from_matlab(blk)


def test_bad_block_objects():
    with pytest.raises(BlockStructureError, match="sizes >= 1"):
        BlockStructure((ComplexFullBlock(0, 1),))
    with pytest.raises(BlockStructureError, match="k >= 1"):
        BlockStructure((RealScalarBlock(0),))


def test_shape_check_message():
    bs = BlockStructure.from_matlab([[1, 1], [2, 2]])
    bs.check_matrix_shape((5, 3, 3))
    with pytest.raises(BlockStructureError, match=r"needs M of shape .* = \(3, 3\)"):
        bs.check_matrix_shape((3, 4))


def test_are_members_matches_is_member():
    bs = BlockStructure.from_matlab([[2, 1], [2, 0], [-1, 0]])
    good = bs.assemble_delta([np.array([[1.0], [2.0j]]), np.array(0.5j), np.array(-0.3)])
    cases = [good]
    for idx, val in (((4, 3), 0.3j), ((0, 3), 1.0), ((2, 1), 0.6j), ((4, 0), 1e-3)):
        bad = good.copy()
        bad[idx] = val  # complex real block, off-block entries, unequal scalar diagonal
        cases.append(bad)
    near = good.copy()
    near[0, 3] = 1e-12  # within the default atol
    cases.append(near)
    stack = np.array(cases)
    want = [bs.is_member(d) for d in stack]
    assert want == [True, False, False, False, False, True]
    assert bs.are_members(stack).tolist() == want
    # one tolerance per matrix: loose enough for the off-block 1e-3 only in the last one
    atol = np.array([1e-9, 1e-9, 1e-9, 1e-9, 1e-2, 1e-9])
    assert bs.are_members(stack, atol).tolist() == [True, False, False, False, True, True]
    assert bs.are_members(stack[:, :4]).tolist() == [False] * 6  # wrong shape
    assert bs.are_members(good).tolist() == []  # 2-D: not a stack
