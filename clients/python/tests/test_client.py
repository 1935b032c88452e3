"""The Python client against the real services (conftest.py starts them)."""

import os

import grpc
import numpy as np
import pytest

import toonstyle

CHARACTERS = ("active", "angry")
CLASSES = ("walk", "bow")


def bvh(bandai, motion, style):
    return os.path.join(bandai, f"dataset-1_{motion}_{style}_001.bvh")


@pytest.fixture(scope="session")
def trained(cluster, bandai):
    """A tiny model "py" trained on 2 characters x 2 motions, with the
    progress events its callback saw."""
    events = []
    with cluster.client() as c:
        seqs = [c.import_motion(bvh(bandai, m, s), character=s, motion_class=m)
                for s in CHARACTERS for m in CLASSES]
        ids = c.add_sequences("py_set", seqs)
        job = c.train("py_set", "py", progress=events.append, mode="paper", rank=4,
                      max_iter=40, pooled_iter=40)
    return {"job": job, "events": events, "ids": ids, "sequences": seqs}


def test_health_of_every_service(client):
    for name in ("extractor", "model", "renderer"):
        assert client.health(name) == "SERVING"
    assert client.health("model", "toonstyle.v1.ModelService") == "SERVING"
    with pytest.raises(toonstyle.NotFound):
        client.health("model", "no.such.Service")


def test_import_bvh_gives_numpy_points(client, bandai):
    seq = client.import_motion(bvh(bandai, "walk", "active"), character="hero",
                               motion_class="walk")
    assert seq.points.shape[1:] == (17, 2) and seq.num_frames > 10
    assert seq.points.dtype == np.float64
    assert np.isfinite(seq.points).all()  # a BVH has every joint
    assert seq.character == "hero" and seq.motion_class == "walk" and seq.fps > 0
    # the pelvis moves over a walk
    assert np.ptp(seq.joint("pelvis")[:, 0]) > 0
    # round trip through the proto keeps every value
    again = toonstyle.Sequence.from_proto(seq.to_proto())
    np.testing.assert_array_equal(again.points, seq.points)


def test_import_keypoint_files_keeps_confidences_and_missing_points(client, keypoints):
    pose = client.import_motion(os.path.join(keypoints, "openpose_body25_sample.json"),
                                format="openpose", character="actor", motion_class="pose",
                                min_confidence=0.3)
    assert pose.points.shape == (pose.num_frames, 17, 2) and pose.num_frames >= 1
    assert pose.space == "image"
    assert pose.confidence is not None and pose.confidence.shape == (pose.num_frames, 17)
    present = np.isfinite(pose.points[..., 0])
    assert present.any()
    # below min_confidence a point is missing (NaN) with confidence 0
    assert (pose.confidence[~present] == 0).all()
    assert (pose.confidence[present] >= 0.3).all()
    coco = client.import_motion(os.path.join(keypoints, "coco17_sample.json"), format="coco")
    assert coco.points.shape[1:] == (17, 2) and coco.num_frames >= 1


def test_sequence_rejects_wrong_shapes():
    with pytest.raises(ValueError, match=r"\(#frames, 17, 2\)"):
        toonstyle.Sequence(points=np.zeros((3, 16, 2)))
    with pytest.raises(ValueError, match="confidence"):
        toonstyle.Sequence(points=np.zeros((3, 17, 2)), confidence=np.ones((2, 17)))


def test_training_reports_progress_and_publishes_a_version(client, trained):
    job, events = trained["job"], trained["events"]
    assert job.state == "SUCCEEDED", job.message
    assert job.version == 1
    assert len(trained["ids"]) == 4
    assert events, "the progress callback was never called"
    assert events[-1].job.state == "SUCCEEDED"
    running = [e for e in events if e.job.state == "RUNNING" and np.isfinite(e.objective)]
    assert len(running) >= 2, [(e.job.state, e.job.stage) for e in events]
    assert {e.job.stage for e in running} >= {"pooled"}
    assert all(0.0 <= e.fraction <= 1.0 for e in events)
    dataset = client.get_dataset("py_set").dataset
    assert sorted(dataset.characters) == sorted(CHARACTERS)
    assert "py" in [m.name for m in client.list_models()]
    assert client.get_model("py").version == 1


def test_model_files_read_with_numpy(cluster, trained):
    files = toonstyle.load_model_files(os.path.join(cluster.data_dir, "models"), "py")
    assert files.version == 1
    assert sorted(files.characters) == sorted(CHARACTERS)
    for name in files.characters:
        v = files.style_weights(name)
        assert v.dtype == np.float64 and v.shape[0] == 4  # rank rows
        assert (v >= 0).all()  # non-negative style factorization
    assert files["U"].shape[1] == 4
    total_frames = sum(s.num_frames for s in trained["sequences"])
    assert files["U"].shape[0] == total_frames


def test_corrupt_model_file_is_refused_by_the_reader(cluster, trained, tmp_path):
    import shutil
    src = os.path.join(cluster.data_dir, "models", "py", "1")
    copy = tmp_path / "repo" / "py" / "1"
    shutil.copytree(src, copy)
    with open(copy / "U.npy", "r+b") as f:
        f.seek(200)
        f.write(b"\x7f\x7f\x7f\x7f")
    with pytest.raises(toonstyle.repository.RepositoryError, match="SHA-256"):
        toonstyle.load_model_files(str(tmp_path / "repo"), "py")


def test_translate_and_encode_give_arrays(client, trained):
    source = trained["sequences"][0]  # active walk
    out = client.translate("py", source, target_character="angry")
    assert out.points.shape == source.points.shape
    assert np.isfinite(out.points).all()
    assert not np.allclose(out.points, source.points)
    codes = client.encode("py", source)
    assert codes.shape == (source.num_frames, 4)
    assert (codes >= 0).all()


def test_render_mp4_with_progress(client, trained, tmp_path):
    source = trained["sequences"][0]
    clip = toonstyle.Sequence(points=source.points[:12], fps=source.fps,
                              character=source.character, space=source.space)
    seen = []
    path = client.render(clip, str(tmp_path / "clip.mp4"), width=160, height=160,
                         progress=seen.append)
    data = open(path, "rb").read()
    assert data[4:8] == b"ftyp", data[:16]  # an ISO base media (MP4) file
    assert seen and seen[-1].frames_done == seen[-1].frames_total == 12


def test_unknown_model_is_not_found_with_the_servers_message(client, trained):
    with pytest.raises(toonstyle.NotFound) as info:
        client.translate("no_such_model", trained["sequences"][0], target_character="angry")
    err = info.value
    assert err.code == grpc.StatusCode.NOT_FOUND
    assert "no_such_model" in err.message
    assert err.service == "model" and err.method == "Translate"
    assert isinstance(err, LookupError)


def test_training_an_unknown_dataset_is_refused_at_the_request(client):
    with pytest.raises(toonstyle.NotFound, match="no_such_set"):
        client.train("no_such_set", "never", rank=4, max_iter=5)
    assert all(j.model != "never" for j in client.list_jobs())


def test_a_cancelled_training_raises_job_failed(client, trained):
    seen = []

    def cancel_when_running(p):
        seen.append(p.job.state)
        if p.job.state == "RUNNING" and "sent" not in seen:
            seen.append("sent")
            client.cancel_job(p.job.id)

    with pytest.raises(toonstyle.JobFailed) as info:
        client.train("py_set", "py_cancelled", progress=cancel_when_running, mode="paper",
                     rank=4, max_iter=20000, pooled_iter=20000)
    assert info.value.job.state == "CANCELLED", info.value.job
    assert "sent" in seen
    assert client.get_job(info.value.job.id).state == "CANCELLED"
    assert "py_cancelled" not in [m.name for m in client.list_models()]


def test_bad_request_is_invalid_argument(client):
    with pytest.raises(toonstyle.InvalidArgument, match="broken.bvh"):
        client.import_motion(b"HIERARCHY\nROOT", format="bvh", file_name="broken.bvh")


def test_deadline_maps_to_deadline_exceeded(cluster, trained):
    long = trained["sequences"][0]
    long = toonstyle.Sequence(points=np.tile(long.points, (40, 1, 1)), fps=long.fps,
                              character=long.character, space=long.space)
    with cluster.client(timeout=0.001) as c:
        with pytest.raises(toonstyle.DeadlineExceeded):
            c.translate("py", long, target_character="angry")


def test_quickstart_example_runs(cluster, bandai, pythonpath, tmp_path):
    import subprocess
    import sys
    here = os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ,
               PYTHONPATH=pythonpath,
               TOONSTYLE_EXTRACTOR=cluster.addresses["extractor"],
               TOONSTYLE_MODEL=cluster.addresses["model"],
               TOONSTYLE_RENDERER=cluster.addresses["renderer"])
    run = subprocess.run([sys.executable, os.path.join(here, "..", "examples", "quickstart.py"),
                          "--bvh-dir", bandai, "--data-dir", cluster.data_dir,
                          "--out", str(tmp_path), "--frames", "10"],
                         env=env, capture_output=True, text=True, timeout=90)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "SUCCEEDED" in run.stdout and "V[tired]" in run.stdout
    with open(tmp_path / "quickstart.mp4", "rb") as f:
        assert f.read(12)[4:8] == b"ftyp"


def test_render_png_frames_and_gif(client, trained, tmp_path):
    source = trained["sequences"][0]
    clip = toonstyle.Sequence(points=source.points[:3], fps=source.fps, space=source.space)
    frames = client.render(clip, format="png", width=64, height=64)
    assert len(frames) == 3 and all(f[:8] == b"\x89PNG\r\n\x1a\n" for f in frames)
    out = client.render(clip, str(tmp_path / "frames"), format="png", width=64, height=64)
    assert sorted(os.listdir(out)) == [f"frame_{i:05d}.png" for i in range(3)]
    gif = client.render(clip, str(tmp_path / "clip.gif"), width=64, height=64)
    assert open(gif, "rb").read(6) in (b"GIF89a", b"GIF87a")
    with pytest.raises(toonstyle.NotFound, match="nobody"):
        client.render(clip, stored_character="nobody")
