"""The value-map optimiser on numpy arrays."""
import numpy as np
import pytest

import vireskill


def scene(n=40):
    affordance = np.zeros((n, n, n))
    affordance[30, 30, 10] = 1.0
    avoidance = np.zeros((n, n, n))
    avoidance[18:22, 10:30, :] = 1.0
    return affordance, avoidance


def test_path_reaches_the_target_in_both_modes():
    affordance, avoidance = scene()
    for mode in ["voxposer", "improved"]:
        opt = vireskill.ValueMapOptimiser(vireskill.OptimiserConfig(mode))
        path = opt.optimise(affordance, [5, 5, 30], avoidance)
        assert path.path.shape[1] == 3 and len(path.path) >= 2
        assert np.linalg.norm(path.path[-1] - [30, 30, 10]) < 1.5, mode
        assert path.raw_path[0].tolist() == [5, 5, 30]
        assert opt.cost_map().shape == affordance.shape


def test_other_layouts_and_dtypes_give_the_same_path():
    affordance, avoidance = scene()
    opt = vireskill.ValueMapOptimiser()
    ref = opt.optimise(affordance, [5, 5, 30], avoidance).path
    fortran = opt.optimise(np.asfortranarray(affordance), [5, 5, 30], np.asfortranarray(avoidance)).path
    single = opt.optimise(affordance.astype(np.float32), [5, 5, 30], avoidance.astype(np.float32)).path
    assert np.array_equal(ref, fortran) and np.array_equal(ref, single)


def test_bad_requests_raise_typed_errors():
    affordance, avoidance = scene()
    opt = vireskill.ValueMapOptimiser()
    with pytest.raises(vireskill.InvalidArgumentError):
        opt.optimise(np.zeros((10, 10, 10)), [1, 1, 1])  # no target voxel
    with pytest.raises(vireskill.InvalidArgumentError):
        opt.optimise(affordance, [1, 1, 1], np.zeros((10, 10, 10)))  # shapes differ
    with pytest.raises(vireskill.InvalidArgumentError) as e:
        opt.optimise(affordance, [99, 1, 1])
    assert e.value.code == "out_of_range"
    bad = affordance.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(vireskill.InvalidArgumentError):
        opt.optimise(bad, [1, 1, 1])
    with pytest.raises(ValueError):
        opt.optimise(np.zeros((10, 10)), [1, 1, 1])
    with pytest.raises(TypeError):
        vireskill.OptimiserConfig("voxposer", sigma=3)
    with pytest.raises(vireskill.InvalidArgumentError):
        vireskill.ValueMapOptimiser(vireskill.OptimiserConfig("voxposer", obstacle_map_gaussian_sigma=0.0))
