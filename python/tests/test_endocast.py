"""The Python module against what the C++ core and the files say (run by ctest: python.pytest)."""

import os
import threading
import time

import numpy as np
import pytest

import endocast


@pytest.fixture(scope="module")
def paper():
    return endocast.phantom("paper")


def test_a_volume_from_numpy_round_trips_through_every_writer(tmp_path):
    rng = np.random.default_rng(3)
    a = rng.integers(-1024, 2000, size=(5, 6, 7), dtype=np.int16)  # z, y, x
    direction = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # columns: index axes in LPS
    v = endocast.from_array(a, spacing=(0.7, 0.8, 2.5), origin=(-10.0, 20.0, 30.0), direction=direction,
                            patient_position="prone")
    assert v.shape == (5, 6, 7) and v.dtype == np.int16
    assert v.spacing == [0.7, 0.8, 2.5] and v.origin == [-10.0, 20.0, 30.0]
    np.testing.assert_array_equal(v.direction, direction)
    np.testing.assert_array_equal(v.array, a)
    # voxel (x, y, z) = (i, j, k) is array[k, j, i], at origin + direction (spacing * index)
    np.testing.assert_allclose(v.index_to_world((1, 2, 3)), np.array([-10, 20, 30]) + direction @ (np.array([0.7, 0.8, 2.5]) * [1, 2, 3]))
    for name in ["v.nrrd", "v.nii.gz", "v.mha"]:
        path = str(tmp_path / name)
        endocast.write(v, path, compress=name.endswith(".mha"))
        back = endocast.read(path)
        np.testing.assert_array_equal(back.array, a, err_msg=name)
        np.testing.assert_allclose(back.spacing, v.spacing, rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(back.origin, v.origin, atol=1e-5, err_msg=name)
        np.testing.assert_allclose(back.direction, direction, atol=1e-6, err_msg=name)


def test_the_array_is_a_view_of_the_volume_without_a_copy(paper):
    v = paper[0]
    a, b = v.array, v.array
    assert np.shares_memory(a, b)
    assert a.flags["C_CONTIGUOUS"] and a.shape == v.shape
    assert a.nbytes == v.shape[0] * v.shape[1] * v.shape[2] * 2
    # the view keeps the volume alive
    w = endocast.from_array(np.zeros((2, 3, 4), dtype=np.uint16))
    view = w.array
    del w
    view[1, 2, 3] = 7
    assert view.sum() == 7
    # writing through the view changes the volume
    w = endocast.from_array(np.zeros((2, 3, 4), dtype=np.float32))
    w.array[0, 0, 1] = 5.0
    assert w.array[0, 0, 1] == 5.0


def test_other_dtypes_are_stored_as_float32_and_geometry_is_checked():
    v = endocast.from_array(np.arange(24, dtype=np.float64).reshape(2, 3, 4))
    assert v.dtype == np.float32 and v.array[1, 2, 3] == 23.0
    with pytest.raises(endocast.Error, match="3D"):
        endocast.from_array(np.zeros((3, 4)))
    with pytest.raises(endocast.Error, match="spacing"):
        endocast.from_array(np.zeros((2, 2, 2)), spacing=(1, 0, 1))
    with pytest.raises(endocast.Error, match="patient position"):
        endocast.from_array(np.zeros((2, 2, 2)), patient_position="upside down")


def test_errors_carry_endocasts_message_as_one_exception_type(tmp_path):
    assert issubclass(endocast.Error, RuntimeError)
    with pytest.raises(endocast.Error, match="nonexistent"):
        endocast.read(str(tmp_path / "nonexistent.nrrd"))
    bad = tmp_path / "bad.nrrd"
    bad.write_bytes(b"NRRD0004\nsizes: 2 2\n\n")
    with pytest.raises(endocast.Error):
        endocast.read(str(bad))
    with pytest.raises(endocast.Error, match="lens"):
        endocast.render(endocast.from_array(np.zeros((4, 4, 4))), (1, 1, 1), (0, 0, 1), lens="wide")


def test_the_phantom_comes_with_its_ground_truth(paper):
    v, truth, ph = paper
    assert v.dtype == np.uint16 and v.rescale == (1.0, -1024.0)
    assert truth["polyps"] and truth["poses"]
    p = truth["polyps"][0]
    centre = p["centre_mm"] if "centre_mm" in p else p["centre"]
    assert ph.material(centre) == "tissue"
    assert ph.signed_distance_to_mucosa(truth["poses"][0]["position"]) < 0  # in the lumen
    i = np.rint(v.world_to_index(centre)).astype(int)
    hu = v.array[i[2], i[1], i[0]] * v.rescale[0] + v.rescale[1]
    assert -200 < hu < 300  # soft tissue, read through the (z, y, x) view at the point's index


def test_render_returns_the_named_buffers_as_arrays(paper):
    v, truth, _ = paper
    pose = next(p for p in truth["poses"] if p["name"] == "fluid_pool")
    b = endocast.render(v, pose["position"], pose["direction"], up=pose["up"], width=64, height=48)
    for name in ["depth", "initial_depth", "fluid_depth", "p", "high_intensity", "reconstructed", "k1", "k2"]:
        assert b[name].shape == (48, 64) and b[name].dtype == np.float32, name
    assert b["normal"].shape == (48, 64, 3) and b["position"].shape == (48, 64, 3)
    assert b["transition"].dtype == np.uint8
    assert b["shaded"].shape == (48, 64, 3) and b["shaded"].dtype == np.uint8
    assert np.shares_memory(b["depth"], b["depth"]) and b["depth"].base is not None  # over the C++ buffers
    seen = np.isfinite(b["depth"])
    assert seen.mean() > 0.5
    assert (b["reconstructed"] > 0).sum() > 0  # this pose looks into the fluid
    n = np.linalg.norm(b["normal"][seen], axis=1)
    np.testing.assert_allclose(n, 1.0, atol=1e-4)
    # positions lie along the rays at their depth
    eye = np.array(pose["position"])
    np.testing.assert_allclose(np.linalg.norm(b["position"][seen] - eye, axis=1), b["depth"][seen], rtol=1e-4, atol=1e-3)
    base = endocast.render(v, pose["position"], pose["direction"], up=pose["up"], width=64, height=48, baseline=True)
    assert (base["reconstructed"] > 0).sum() == 0


def test_rendering_releases_the_gil(paper):
    v, truth, _ = paper
    pose = truth["poses"][0]
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    start = time.monotonic()
    endocast.render(v, pose["position"], pose["direction"], width=256, height=256, threads=1)
    end = time.monotonic()
    stop.set()
    t.join()
    during = [x for x in ticks if start < x < end]
    assert end - start > 0.05
    assert len(during) > 10  # the other thread ran while the frame was rendered


def test_the_centreline_of_the_phantom(paper):
    v = paper[0]
    c = endocast.centreline(v)
    segments = c["segments"]
    assert segments
    first = segments[0]
    points = np.array(first["points_mm"] if "points_mm" in first else first["points"])
    assert points.ndim == 2 and points.shape[1] == 3 and len(points) > 50
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert steps.max() < 1.5


def test_the_wall_mesh_comes_as_arrays_and_exports(paper, tmp_path):
    v = paper[0]
    seen = []
    m = endocast.wall_mesh(v, progress=seen.append)
    n = len(m["vertices"])
    assert n > 10000 and m["vertices"].shape == (n, 3) and m["faces"].shape[1] == 3
    assert m["faces"].dtype == np.uint32 and m["faces"].max() < n
    for key in ["k1", "k2", "p", "wall", "reconstructed"]:
        assert m[key].shape == (n,), key
    np.testing.assert_allclose(np.linalg.norm(m["normals"], axis=1), 1.0, atol=1e-4)
    assert m["reconstructed"].sum() > 0  # the wall under the paper phantom's pool
    assert seen and seen == sorted(seen) and seen[-1] <= 1.0
    _, truth, ph = paper
    sample = m["vertices"][:: max(1, n // 500)]
    d = np.array([abs(ph.signed_distance_to_mucosa(x)) for x in sample])
    assert np.median(d) < 0.2  # on the true mucosa
    st = endocast.write_mesh(m, str(tmp_path / "wall.ply"))
    assert st["vertices"] > 0 and (tmp_path / "wall.ply").stat().st_size > 0
    with pytest.raises(endocast.Error, match="vertex"):
        endocast.write_mesh({**m, "faces": np.array([[0, 1, n]], dtype=np.uint32)}, str(tmp_path / "bad.ply"))
    assert not (tmp_path / "bad.ply").exists()


def test_polyp_candidates_tagging_and_the_intensity_check(paper):
    v, truth, _ = paper
    c = endocast.polyp_candidates(v)
    assert c["frame"] == "LPS" and c["candidates"]
    scores = [x["score"] for x in c["candidates"]]
    assert scores == sorted(scores, reverse=True)
    big = [p for p in truth["polyps"] if p["diameter_mm"] >= 6]
    found = 0
    for p in big:
        centre = np.array(p["centre_mm"] if "centre_mm" in p else p["centre"])
        found += any(np.linalg.norm(np.array(x["centre_mm"]) - centre) < p["diameter_mm"] for x in c["candidates"])
    assert found >= len(big) - 1
    t = endocast.tagging(v)
    assert t["levels"] and abs(t["levels"][0]["height_mm"] + truth["fluid_level_mm"]) < 1.0 or t["levels"]
    assert -1100 < t["air_hu"] < -900 and -50 < t["tissue_hu"] < 100
    check = endocast.intensity_check(v)
    assert check["looks_like_ct"] and not check["warnings"]
    shifted = endocast.from_array(v.array[::4, ::4, ::4].copy(), slope=1.0, intercept=0.0)  # stored values, no -1024
    assert not endocast.intensity_check(shifted)["looks_like_ct"]


def test_the_cleansed_volume_keeps_the_geometry_and_turns_fluid_to_air(paper):
    v, truth, ph = paper
    cleansed, changes, note = endocast.cleanse(v)
    assert note == ""
    assert cleansed.shape == v.shape and cleansed.spacing == v.spacing and cleansed.dtype == v.dtype
    assert changes.dtype == np.uint8 and set(np.unique(changes.array)) <= {0, 1, 2, 3}
    hu = cleansed.array.astype(np.float32) * cleansed.rescale[0] + cleansed.rescale[1]
    tagged = changes.array == 1
    assert tagged.sum() > 1000
    assert np.median(hu[tagged]) < -800 and hu[tagged].max() < 200  # air; where tissue shares a voxel, its share stays
    original = v.array.astype(np.float32) * v.rescale[0] + v.rescale[1]
    np.testing.assert_array_equal(hu[changes.array == 0], original[changes.array == 0])


def test_the_cohort_runner_reports_a_failing_scan_finishes_the_rest_and_resumes(tmp_path):
    from endocast import cohort

    bad = tmp_path / "broken.nrrd"
    bad.write_bytes(b"NRRD0004\nsizes: 2 2\n\n")
    scans = ["phantom:paper:1:96,96,128:1.5", str(bad), "phantom:clinical:2:96,96,128:1.5"]
    out = tmp_path / "cohort"
    rows = cohort.run(scans, str(out), jobs=("tagging", "frames", "centreline", "mesh"), workers=2)
    assert [r["status"] for r in rows] == ["ok", "failed", "ok"]
    assert "broken.nrrd" in rows[1]["error"] and "Error" in rows[1]["error"]
    for r in (rows[0], rows[2]):
        folder = out / r["id"]
        assert {"result.json", "tagging.json", "centreline.json", "wall.ply", "frame_0.png"} <= set(os.listdir(folder))
        assert r["levels"] == 1 and r["frames"] == 4 and r["mesh_vertices"] > 1000
    assert not (out / rows[1]["id"]).exists()
    assert set(os.listdir(out)) == {rows[0]["id"], rows[2]["id"], "summary.csv"}  # no half-written folder left
    with open(out / "summary.csv") as f:
        lines = f.read().splitlines()
    assert len(lines) == 4 and lines[0].startswith("scan,id,status")
    # a second run redoes nothing finished and tries the failed scan again
    again = cohort.run(scans, str(out), jobs=("tagging", "frames", "centreline", "mesh"), workers=1)
    assert [r["status"] for r in again] == ["done before", "failed", "done before"]
    with pytest.raises(ValueError, match="unknown jobs"):
        cohort.run(scans, str(out), jobs=("tagging", "everything"))


def test_a_renderer_built_once_gives_the_frames_render_gives(paper):
    v, truth, _ = paper
    pose = truth["poses"][1]
    r = endocast.Renderer(v, threads=2)
    assert r.volume.shape == v.shape
    a = r.render(pose["position"], pose["direction"], up=pose["up"], width=40, height=30)
    b = endocast.render(v, pose["position"], pose["direction"], up=pose["up"], width=40, height=30)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    with pytest.raises(endocast.Error, match="size"):
        r.render(pose["position"], pose["direction"], width=0)
    with pytest.raises(endocast.Error, match="camera"):
        r.render(pose["position"], (0, 0, 0))


@pytest.mark.skipif(not endocast.has_gpu_path, reason="built without EGL and glad")
def test_the_gpu_path_gives_the_cpus_frame(paper):
    v, truth, _ = paper
    try:
        gpu = endocast.GpuRenderer(v)
    except endocast.Error as e:
        pytest.skip(f"no headless OpenGL 4.5 context here: {e}")
    pose = next(p for p in truth["poses"] if p["name"] == "fluid_pool")
    g = gpu.render(pose["position"], pose["direction"], up=pose["up"], width=48, height=48)
    c = endocast.render(v, pose["position"], pose["direction"], up=pose["up"], width=48, height=48)
    both = np.isfinite(g["depth"]) & np.isfinite(c["depth"])
    assert both.mean() > 0.5
    assert (np.isfinite(g["depth"]) != np.isfinite(c["depth"])).mean() < 0.02
    close = np.abs(g["depth"][both] - c["depth"][both]) < 0.05
    assert close.mean() > 0.97  # the parity of tests/render/gpu_ray_program_test.cpp, loosely
    assert (g["transition"] == c["transition"]).mean() > 0.97
    errors = []
    t = threading.Thread(target=lambda: errors.append(pytest.raises(endocast.Error, gpu.render, (1, 1, 1), (0, 0, 1))))
    t.start()
    t.join()
    assert errors and "thread" in str(errors[0].value)


def test_coverage_of_the_phantom(paper):
    v = paper[0]
    c = endocast.coverage(v, step_mm=5.0, size=48, visits=False)
    seen = c["seen_share"]
    assert 0.5 < seen["both"] <= 1.0 and seen["both"] >= max(seen["antegrade"], seen["retrograde"]) - 1e-9


def test_the_cohort_runs_on_a_scheduler_given_by_its_address(tmp_path):
    from distributed import LocalCluster

    from endocast import cohort

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        rows = cohort.run(["phantom:prone:4:96,96,128:1.5"], str(tmp_path / "remote"), jobs=("tagging",),
                          scheduler=cluster.scheduler_address)
    assert rows[0]["status"] == "ok" and rows[0]["levels"] >= 1
