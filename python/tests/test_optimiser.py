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


def test_maps_are_read_in_place_and_other_layouts_are_refused():
    affordance, avoidance = scene()
    opt = vireskill.ValueMapOptimiser()
    ref = opt.optimise(affordance, [5, 5, 30], avoidance).path
    # No copy is made, so a wrong dtype or layout is an error naming what is expected, never a silent conversion.
    with pytest.raises(TypeError, match="float64"):
        opt.optimise(affordance.astype(np.float32), [5, 5, 30])
    with pytest.raises(TypeError, match="C-contiguous"):
        opt.optimise(np.asfortranarray(affordance), [5, 5, 30])
    with pytest.raises(TypeError, match="C-contiguous"):
        opt.optimise(affordance[:, :, ::2], [5, 5, 10])
    converted = opt.optimise(np.ascontiguousarray(np.asfortranarray(affordance)), [5, 5, 30], avoidance).path
    assert np.array_equal(ref, converted)


def test_the_gil_is_released_while_it_runs():
    import threading

    affordance, avoidance = scene(120)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(1)

    t = threading.Thread(target=count)
    opt = vireskill.ValueMapOptimiser()
    t.start()
    before = len(ticks)
    for _ in range(3):
        opt.optimise(affordance, [5, 5, 30], avoidance)
    during = len(ticks) - before
    stop.set()
    t.join()
    assert during > 1000  # the other thread kept running while C++ worked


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
    with pytest.raises(TypeError):  # settings are keywords: a second positional is refused
        vireskill.OptimiserConfig("voxposer", 2.0)
    tuned = vireskill.OptimiserConfig("improved", max_expansions=5, threads=0)
    assert (tuned.mode, tuned.max_expansions, tuned.threads, tuned.max_steps) == ("improved", 5, 0, 300)
    with pytest.raises(vireskill.InvalidArgumentError):
        vireskill.ValueMapOptimiser(vireskill.OptimiserConfig("voxposer", obstacle_map_gaussian_sigma=0.0))
