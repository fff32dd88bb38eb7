"""cad-label without a browser: the border carried through poses (analytic scenes), saving and its
conflicts, atomic files, the server's refusals, and bad input."""

import errno
import json
import math
import os
import threading
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag1 import Reader, Writer
from typer.testing import CliRunner

from cad_layer.mount_check import ground_plane
from cad_train.cli.label import Prefill, SessionOptions, app, open_session
from cad_train.data.labels import FREE, NEGATIVE, OTHER, THIN, read_categories, read_depths, write_depths
from cad_train.label.frames import NO_REVISION, Conflict, carry_border, heights_over_the_way
from cad_train.label.server import LabelServer
from tests.tiny import tiny_dataset

N, R = 64, 15.0
ANGLES = -np.pi + (np.arange(N) + 0.5) * 2 * np.pi / N


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    root = tmp_path_factory.mktemp("label")
    folder = tiny_dataset(root / "data", frames=4, bag=root / "run.bag")
    for f in (folder / "cad").glob("*.data"):  # start unlabelled, as a user's own frames are
        f.unlink()
    for f in (folder / "cad").glob("*.category"):
        f.unlink()
    return folder


@pytest.fixture
def session(sequence):
    for f in (sequence / "cad").glob("*.data"):
        f.unlink()
    return open_session(sequence, SessionOptions(Prefill.none, directions=N, radius=R))


def _pose(x=0.0, y=0.0, yaw=0.0):
    pose = np.eye(4)
    pose[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    pose[:2, 3] = x, y
    return pose


def test_a_border_carried_through_a_pure_rotation_shifts_by_whole_directions():
    depths = 3.0 + np.arange(N) % 5 * 0.1
    cats = np.arange(N) % 2 * THIN + (1 - np.arange(N) % 2) * OTHER
    step = 2 * np.pi / N
    # frame B is frame A turned left by 3 directions: A's ray j is B's ray j - 3
    moved = np.linalg.inv(_pose(yaw=3 * step))
    new, new_cats = carry_border(depths, cats.astype(np.uint8), ANGLES, moved, R)
    np.testing.assert_allclose(new, np.roll(depths, -3), atol=1e-9)
    np.testing.assert_array_equal(new_cats, np.roll(cats, -3))


def test_a_wall_carried_towards_the_robot_is_nearer_by_the_travel():
    # a straight wall at x = 6 m in frame A (the rays within +-40 deg of ahead); B is 1 m further on
    ahead = np.abs(ANGLES) < math.radians(40)
    depths = np.where(ahead, 6.0 / np.cos(ANGLES), R)
    cats = np.where(ahead, OTHER, FREE).astype(np.uint8)
    new, new_cats = carry_border(np.minimum(depths, R), cats, ANGLES, np.linalg.inv(_pose(x=1.0)), R)
    seen = np.abs(ANGLES) < math.radians(30)  # inside the wall's span seen from B
    np.testing.assert_allclose(new[seen], 5.0 / np.cos(ANGLES[seen]), atol=0.02)
    assert (new_cats[seen] == OTHER).all()
    behind = np.abs(ANGLES) > math.radians(120)
    assert (new[behind] == R).all() and (new_cats[behind] == FREE).all()


def test_a_pole_one_direction_wide_is_carried_as_a_facet():
    depths, cats = np.full(N, R), np.full(N, FREE, np.uint8)
    depths[N // 2], cats[N // 2] = 4.0, THIN  # straight ahead (ray N/2 is centred just left of +x)
    new, new_cats = carry_border(depths, cats, ANGLES, np.linalg.inv(_pose(x=1.0)), R)
    j = int(np.argmin(new))
    assert j == N // 2 and new[j] == pytest.approx(3.0, abs=0.01) and new_cats[j] == THIN
    assert (np.delete(new, j) == R).all()


def _ground(step_at=None, step=0.0, drop_at=None, drop=0.0):
    """A tilted street sampled every 0.1 m within 14 m (a slope of 5% along x, 2% along y, 0.3 m
    off the mount's plane); optionally a curb of `step` m for y < -step_at, a drop of `drop` m for
    x > drop_at."""
    x, y = np.meshgrid(np.arange(-14, 14, 0.1), np.arange(-14, 14, 0.1))
    xy = np.column_stack([x.ravel(), y.ravel()])
    xy = xy[(np.hypot(*xy.T) < 14) & (np.hypot(*xy.T) > 2.5)]  # the sensor's blind ring
    z = 0.3 + 0.05 * xy[:, 0] + 0.02 * xy[:, 1]
    if step_at is not None:
        z += np.where(xy[:, 1] < -step_at, step, 0.0)
    if drop_at is not None:
        z -= np.where(xy[:, 0] > drop_at, drop, 0.0)
    return xy, z


def test_the_ground_plane_of_a_tilted_street_with_objects_on_it():
    xy, z = _ground()
    objects = np.random.default_rng(0).random(len(z)) < 0.1
    np.testing.assert_allclose(ground_plane(xy, np.where(objects, z + 1.0, z)), [0.3, 0.05, 0.02], atol=1e-6)


def test_heights_over_the_way_keep_a_slope_as_ground_and_show_curbs_and_drops():
    xy, z = _ground()
    assert np.abs(heights_over_the_way(xy, z)).max() < 0.03  # 5% slope, 0.3 m off the mount: ground
    xy, z = _ground(step_at=5.0, step=0.15, drop_at=8.0, drop=0.4)
    h = heights_over_the_way(xy, z)
    ahead = np.abs(xy[:, 1]) < 1.0
    face = (xy[:, 1] < -5.0) & (xy[:, 1] > -5.3) & (np.abs(xy[:, 0]) < 1.0)  # just past the curb
    assert np.median(h[face]) == pytest.approx(0.15, abs=0.03)
    assert np.abs(h[(xy[:, 1] < -7.0) & (np.abs(xy[:, 0]) < 1.0)]).max() < 0.05  # on the sidewalk
    edge = ahead & (xy[:, 0] > 8.0) & (xy[:, 0] < 8.3)
    assert np.median(h[edge]) == pytest.approx(-0.4, abs=0.03)
    assert np.abs(h[ahead & (xy[:, 0] > 3) & (xy[:, 0] < 7.5)]).max() < 0.03


def test_save_writes_both_files_and_refuses_a_stale_revision(session, sequence):
    label = session.label(1)
    assert label.source == "free" and label.revision == NO_REVISION and (label.depths == R).all()
    depths, cats = np.full(N, 4.0), np.full(N, NEGATIVE)
    first = session.save(1, depths, cats, NO_REVISION)
    np.testing.assert_array_equal(read_depths(sequence / "cad" / "000001.data", N), depths)
    np.testing.assert_array_equal(read_categories(sequence / "cad" / "000001.category", N), cats)
    assert session.label(1).revision == first and session.label(1).source == "labels"
    with pytest.raises(Conflict):  # a second tab that read the frame before the first save
        session.save(1, np.full(N, 5.0), cats, NO_REVISION)
    assert (read_depths(sequence / "cad" / "000001.data") == 4.0).all()
    second = session.save(1, np.full(N, 5.0), cats, first)
    assert second != first and session.summary()["labelled"] == 1


@pytest.mark.parametrize(
    ("depths", "cats", "message"),
    [
        (np.full(N - 1, 3.0), np.zeros(N - 1), "holds 64 depths"),
        (np.full(N, np.nan), np.zeros(N), "finite"),
        (np.full(N, R + 1), np.zeros(N), "within 0..15"),
        (np.full(N, 3.0), np.full(N, 7), "codes 0..4"),
        ("nope", np.zeros(N), "lists of numbers"),
    ],
)
def test_a_label_of_the_wrong_shape_or_values_is_refused_and_nothing_written(session, sequence, depths, cats, message):
    with pytest.raises(ValueError, match=message):
        session.save(2, depths, cats, NO_REVISION)
    assert not (sequence / "cad" / "000002.data").exists()


def test_a_label_file_of_another_size_is_reported_and_kept(session, sequence):
    path = sequence / "cad" / "000003.data"
    write_depths(path, np.full(32, 2.0))
    with pytest.raises(ValueError, match="holds 32 directions, expected 64"):
        session.label(3)
    assert path.stat().st_size == 32 * 8


def test_a_category_file_with_unknown_codes_is_reported(session, sequence):
    write_depths(sequence / "cad" / "000003.data", np.full(N, 2.0))
    (sequence / "cad" / "000003.category").write_bytes(bytes([7]) * N)
    with pytest.raises(ValueError, match="category codes must be 0..4"):
        session.label(3)


def test_a_full_disk_leaves_the_old_label_whole_and_no_temporary_file(session, sequence, monkeypatch):
    revision = session.save(0, np.full(N, 3.0), np.full(N, OTHER), NO_REVISION)

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space"):
        session.save(0, np.full(N, 9.0), np.full(N, OTHER), revision)
    assert (read_depths(sequence / "cad" / "000000.data", N) == 3.0).all()
    assert not list((sequence / "cad").glob(".*.tmp"))


@pytest.fixture
def server(session):
    srv = LabelServer(session, port=0)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    yield srv
    srv.shutdown()
    srv.server_close()


def _request(srv, path, body=None, method="GET", headers=None):
    request = urllib.request.Request(srv.url.rstrip("/") + path, data=body, method=method, headers=headers or {})
    try:
        with urllib.request.urlopen(request, timeout=10) as reply:
            return reply.status, reply.read()
    except urllib.error.HTTPError as error:
        return error.code, error.read()


def test_the_server_serves_its_page_the_cloud_and_the_label(server, session):
    status, page = _request(server, "/")
    assert status == 200 and b"cad-label" in page
    status, raw = _request(server, "/api/frames/0/cloud")
    cloud = np.frombuffer(raw, np.float32).reshape(-1, 5)
    np.testing.assert_array_equal(cloud, session.cloud(0))
    assert set(np.unique(cloud[:, 4])) <= {0.0, 1.0, 2.0}
    status, raw = _request(server, "/api/frames/2/label")
    assert status == 200 and json.loads(raw)["revision"] == NO_REVISION


def test_the_server_refuses_foreign_origins_hosts_paths_and_bad_bodies(server, sequence):
    own = server.url.split("/")[2]
    body = json.dumps({"depths": [3.0] * N, "categories": [OTHER] * N, "base": NO_REVISION}).encode()
    json_type = {"Content-Type": "application/json"}
    assert _request(server, "/api/frames/1/label", body, "PUT", json_type)[0] == 403  # no Origin
    evil = {**json_type, "Origin": "http://evil.example"}
    assert _request(server, "/api/frames/1/label", body, "PUT", evil)[0] == 403
    assert _request(server, "/api/session", headers={"Host": "evil.example"})[0] == 403  # DNS rebinding
    assert _request(server, "/assets/../frames.py")[0] == 404
    assert _request(server, "/assets/%2e%2e/frames.py")[0] == 404
    assert _request(server, "/api/frames/99/label")[0] == 404
    assert not (sequence / "cad" / "000001.data").exists()
    ok = {**json_type, "Origin": f"http://{own}"}
    assert _request(server, "/api/frames/1/label", b"{not json", "PUT", ok)[0] == 400
    status, raw = _request(server, "/api/frames/1/label", body, "PUT", ok)
    assert status == 200 and json.loads(raw)["labelled"] == 1
    status, raw = _request(server, "/api/frames/1/label", body, "PUT", ok)  # the same base again
    on_disk = json.loads(_request(server, "/api/frames/1/label")[1])["revision"]
    assert status == 409 and json.loads(raw)["revision"] == on_disk


def test_bad_data_gives_a_clear_message(tmp_path, sequence):
    runner = CliRunner()
    (tmp_path / "empty").mkdir()
    result = runner.invoke(app, [str(tmp_path / "empty"), "--no-browser", "--prefill", "none"])
    assert result.exit_code == 2 and "no sequences/<name>/velodyne folders" in result.output
    result = runner.invoke(app, [str(tmp_path / "nowhere"), "--no-browser"])
    assert result.exit_code == 2 and "no such file or folder" in result.output
    result = runner.invoke(app, [str(sequence), "--no-browser", "--prefill", "none", "--ego-box", "1,x,1,1"])
    assert result.exit_code == 2 and "--ego-box: give front,back,left,right" in result.output
    result = runner.invoke(app, [str(sequence), "--no-browser", "--prefill", "none", "--ego-box", "1,1,1"])
    assert result.exit_code == 2 and "ego box" in result.output
    (tmp_path / "notes.txt").write_text("hi")
    result = runner.invoke(app, [str(tmp_path / "notes.txt"), "--no-browser"])
    assert result.exit_code == 2 and "ROS 1 bag" in result.output


def _copy_bag(source: Path, target: Path, keep) -> None:
    with Reader(source) as reader, Writer(target) as writer:
        connections = {}
        for c in reader.connections:
            if keep(c):
                connections[c.id] = writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
        for c, stamp, raw in reader.messages():
            if c.id in connections:
                writer.write(connections[c.id], stamp, raw)


def test_a_bag_is_converted_once_and_a_bag_without_tf_or_clouds_is_refused(sequence, tmp_path):
    bag = sequence.parents[2] / "run.bag"
    copy = tmp_path / "run.bag"
    copy.write_bytes(bag.read_bytes())
    labelled = open_session(copy, SessionOptions(Prefill.none, directions=N))
    assert len(labelled) == 4 and labelled.sequence.path == tmp_path / "run.cad-label"
    _copy_bag(bag, tmp_path / "no_tf.bag", lambda c: c.topic not in ("/tf", "/tf_static"))
    with pytest.raises(ValueError, match="no cloud could be placed"):
        open_session(tmp_path / "no_tf.bag", SessionOptions(Prefill.none))
    _copy_bag(bag, tmp_path / "no_clouds.bag", lambda c: c.msgtype != "sensor_msgs/msg/PointCloud2")
    with pytest.raises(ValueError, match="no PointCloud2 topic"):
        open_session(tmp_path / "no_clouds.bag", SessionOptions(Prefill.none))


def test_an_auto_labels_confidence_is_shown_until_a_person_saves_over_it(session):
    """cad-train autolabel's sidecar comes with the label; saving the frame (reviewed) removes it."""
    from cad_train.data.labels import write_confidence

    depths, categories = np.full(N, R), np.zeros(N, np.uint8)
    revision = session.save(0, depths.tolist(), categories.tolist(), session.revision(0))
    confidence = np.linspace(0.0, 1.0, N)
    sidecar = session.cad_dir / f"{session.name(0)}.confidence"
    write_confidence(sidecar, confidence)
    shown = session.label(0).as_dict()["confidence"]
    assert shown == pytest.approx(confidence, abs=1e-3)
    sidecar.write_bytes(b"\x00" * 8)  # another length than the label's: not this label's confidence
    assert session.label(0).confidence is None
    write_confidence(sidecar, confidence)
    session.save(0, depths.tolist(), categories.tolist(), revision)
    assert not sidecar.exists() and session.label(0).as_dict()["confidence"] is None
