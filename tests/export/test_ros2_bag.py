"""trajectory.mcap plays with no other file: read back with mcap_ros2's reader and with rerun's
MCAP loader, every topic, schema, QoS profile and time is checked, and the robot's frames
composed from /tf_static and /tf put the tool where pinocchio's FK puts it."""
from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from propcover.export.ros2_bag import (CHANNELS, SIM_TOPICS, TOPIC_ARM_TRAJECTORY, TOPIC_CLOCK, TOPIC_CONTACT,
                                       TOPIC_CONTACT_MARKERS, TOPIC_JOINT_STATES, TOPIC_ROBOT_DESCRIPTION,
                                       TOPIC_SIM_CONTACT_FORCE, TOPIC_SIM_JOINT_STATES, TOPIC_SIM_TF,
                                       TOPIC_SIM_WRENCH, TOPIC_TF, TOPIC_TF_STATIC, TOPIC_VEHICLE_TRAJECTORY,
                                       qos_profile, write_mcap)
from propcover.export.urdf_frames import UrdfFrames
from propcover.plugins.robot.kinematics import Kinematics
from propcover.plugins.simulate.artifacts import Simulation

#: 2024-06-01T12:00:00Z in ns: a start time no clock gives by accident
START_NS = 1_717_243_200_000_000_000
ONE_SHOT = {TOPIC_ROBOT_DESCRIPTION, TOPIC_TF_STATIC, TOPIC_ARM_TRAJECTORY, TOPIC_VEHICLE_TRAJECTORY}
STREAMS = {TOPIC_CLOCK, TOPIC_TF, TOPIC_JOINT_STATES, TOPIC_CONTACT, TOPIC_CONTACT_MARKERS}
TYPES = {
    TOPIC_ROBOT_DESCRIPTION: "std_msgs/msg/String", TOPIC_TF_STATIC: "tf2_msgs/msg/TFMessage",
    TOPIC_ARM_TRAJECTORY: "trajectory_msgs/msg/JointTrajectory",
    TOPIC_VEHICLE_TRAJECTORY: "trajectory_msgs/msg/MultiDOFJointTrajectory",
    TOPIC_CLOCK: "rosgraph_msgs/msg/Clock", TOPIC_TF: "tf2_msgs/msg/TFMessage",
    TOPIC_JOINT_STATES: "sensor_msgs/msg/JointState", TOPIC_CONTACT: "std_msgs/msg/Bool",
    TOPIC_CONTACT_MARKERS: "visualization_msgs/msg/MarkerArray",
}


@pytest.fixture(scope="module")
def bag(small_traj, uvms, tmp_path_factory):
    """{topic: [(log_time_ns, ros_msg)]}, {topic: channel}, {topic: schema} of the small run's MCAP,
    decoded by mcap_ros2 (its reader module is deprecated for ``make_reader`` + its DecoderFactory)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    f = write_mcap(small_traj, uvms, tmp_path_factory.mktemp("mcap") / "trajectory.mcap", start_time_ns=START_NS)
    msgs: dict[str, list] = defaultdict(list)
    channels, schemas = {}, {}
    with open(f, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, ros in reader.iter_decoded_messages(log_time_order=False):
            msgs[channel.topic].append((message.log_time, ros))
            channels[channel.topic], schemas[channel.topic] = channel, schema
    return f, msgs, channels, schemas


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _matrix(tf) -> np.ndarray:
    T = np.eye(4)
    r, t = tf.transform.rotation, tf.transform.translation
    T[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
    T[:3, 3] = [t.x, t.y, t.z]
    return T


def test_every_topic_with_its_schema_and_qos(bag):
    _, msgs, channels, schemas = bag
    assert set(msgs) == ONE_SHOT | STREAMS == set(CHANNELS) - set(SIM_TOPICS)  # no simulation: no /sim
    for topic, channel in channels.items():
        assert schemas[topic].name == TYPES[topic] and schemas[topic].encoding == "ros2msg"
        assert channel.message_encoding == "cdr"
        (profile,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert profile["reliability"] == 1 and profile["history"] == 1  # RELIABLE, KEEP_LAST
        assert profile["durability"] == (1 if topic in ONE_SHOT else 2)  # TRANSIENT_LOCAL / VOLATILE
        assert profile["depth"] == (1 if topic in ONE_SHOT else 10)
        assert profile["deadline"] == profile["lifespan"] == {"sec": 9223372036, "nsec": 854775807}
        assert profile["liveliness"] == 1 and profile["avoid_ros_namespace_conventions"] is False
    assert channels[TOPIC_TF_STATIC].metadata["offered_qos_profiles"] == qos_profile("transient_local", 1)


def test_log_times_start_at_the_start_time_and_increase(bag, small_traj):
    _, msgs, _, _ = bag
    expected = START_NS + np.round(small_traj.t_u * 1e9).astype(np.int64)
    assert min(t for v in msgs.values() for t, _ in v) == START_NS
    for topic in ONE_SHOT:
        assert [t for t, _ in msgs[topic]] == [START_NS], topic
    for topic in STREAMS:
        times = np.array([t for t, _ in msgs[topic]])
        assert np.array_equal(times, expected), topic
        assert np.all(np.diff(times) > 0), topic
    for topic in (TOPIC_TF, TOPIC_JOINT_STATES):
        for t, m in msgs[topic]:
            stamps = [_ns(tf.header.stamp) for tf in m.transforms] if topic == TOPIC_TF else [_ns(m.header.stamp)]
            assert stamps == [t] * len(stamps)
    assert [_ns(m.clock) for _, m in msgs[TOPIC_CLOCK]] == expected.tolist()
    (_, jt), = msgs[TOPIC_ARM_TRAJECTORY]
    assert _ns(jt.header.stamp) == START_NS  # the trajectory starts at its header stamp


def test_robot_description_and_the_frames_of_every_link(bag, uvms):
    _, msgs, _, _ = bag
    (_, desc), = msgs[TOPIC_ROBOT_DESCRIPTION]
    assert desc.data == uvms.urdf
    tree = UrdfFrames.parse(uvms.urdf)
    (_, static), = msgs[TOPIC_TF_STATIC]
    fixed = {(j.parent, j.child) for j in tree.joints if not j.moving}
    assert {(tf.header.frame_id, tf.child_frame_id) for tf in static.transforms} == fixed
    moving = {("world", "base_link")} | {(j.parent, j.child) for j in tree.joints if j.moving}
    for _, m in msgs[TOPIC_TF]:
        assert {(tf.header.frame_id, tf.child_frame_id) for tf in m.transforms} == moving
    # every link is reachable from world through /tf_static and /tf (one tree, no second parent)
    parents = [child for _, child in fixed | moving]
    assert len(parents) == len(set(parents)) and set(parents) == set(tree.links)


def test_the_frames_put_the_tool_where_pinocchio_does(bag, small_traj, uvms):
    """Compose world → tool_link from the messages alone, as a tf2 buffer would."""
    _, msgs, _, _ = bag
    (_, static), = msgs[TOPIC_TF_STATIC]
    kin = Kinematics(uvms)
    p_ref, n_ref = kin.tool_pose(small_traj.xi_u)
    markers = msgs[TOPIC_CONTACT_MARKERS]
    for k in range(0, len(small_traj.t_u), 7):
        edges = {tf.child_frame_id: (tf.header.frame_id, _matrix(tf)) for tf in [*static.transforms,
                                                                                 *msgs[TOPIC_TF][k][1].transforms]}
        T, frame = np.eye(4), uvms.tool_frame
        while frame != "world":
            parent, M = edges[frame]
            T, frame = M @ T, parent
        assert np.allclose(T[:3, 3], p_ref[k], atol=1e-9) and np.allclose(T[:3, 0], n_ref[k], atol=1e-9)
        point = next(mk for mk in markers[k][1].markers if mk.ns == "cleaned_point")
        pos = point.pose.position
        assert np.allclose([pos.x, pos.y, pos.z], p_ref[k], atol=1e-9)


def test_markers_follow_the_contact_state(bag, small_traj, uvms):
    _, msgs, _, _ = bag
    contact = small_traj.contact_u.astype(bool)
    assert contact.any() and (~contact).any()
    assert [m.data for _, m in msgs[TOPIC_CONTACT]] == contact.tolist()
    for (_, arr), c in zip(msgs[TOPIC_CONTACT_MARKERS], contact):
        by_ns = {mk.ns: mk for mk in arr.markers}
        assert set(by_ns) == {"tool_disk", "cleaned_point", "tool_axis", "state"}
        assert all(mk.header.frame_id == "world" for mk in arr.markers)
        assert by_ns["cleaned_point"].action == (0 if c else 2)  # ADD / DELETE
        assert by_ns["state"].text == ("contact" if c else "lift-off")
        disk = by_ns["tool_disk"]
        assert disk.type == 3 and disk.scale.x == pytest.approx(2 * uvms.tool_radius_m)
        assert (disk.color.g > disk.color.r) == bool(c)  # green on contact, orange on lift-off


def test_rerun_loads_the_mcap_with_the_robot(bag, uvms):
    """rerun's MCAP loader turns /robot_description into the robot's geometry, /tf into frames."""
    from rerun.chunk import McapReader

    f = bag[0]
    reader = McapReader(f)
    assert reader.time_bounds()[0] == START_NS
    entities: dict[str, set[str]] = defaultdict(set)
    child_frames: set[str] = set()
    for chunk in reader.stream().to_chunks():
        batch = chunk.to_record_batch()
        entities[str(chunk.entity_path)].update(batch.schema.names)
        if str(chunk.entity_path) in (TOPIC_TF, TOPIC_TF_STATIC) and "Transform3D:child_frame" in batch.schema.names:
            child_frames.update(c for row in batch.column("Transform3D:child_frame").to_pylist() for c in row)
    tree = UrdfFrames.parse(uvms.urdf)
    visual_links = {"base_link", "arm2_home", "alpha_base_link", "m2_1_1_link", "m2_link", "m2_1_3_link", "m1_link",
                    "tool_link"}
    for link in visual_links:
        assert any(e.startswith(f"/{tree.name}/visual_geometries/{link}/") for e in entities), link
    assert child_frames == set(tree.links)  # every link gets its frame from /tf_static or /tf
    assert set(STREAMS | ONE_SHOT) <= set(entities)


def test_without_a_robot_only_the_trajectory_channels(small_traj, tmp_path):
    from mcap.reader import make_reader

    f = write_mcap(small_traj, None, tmp_path / "t.mcap", start_time_ns=0)
    with open(f, "rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert topics == {TOPIC_ARM_TRAJECTORY, TOPIC_VEHICLE_TRAJECTORY, TOPIC_CLOCK, TOPIC_TF, TOPIC_JOINT_STATES,
                      TOPIC_CONTACT}


def test_urdf_frames_agree_with_pinocchio_on_every_link(small_traj, uvms):
    from propcover.export.urdf_frames import pose_matrices

    tree = UrdfFrames.parse(uvms.urdf)
    kin = Kinematics(uvms)
    XI = small_traj.xi_u[::5]
    root = pose_matrices(XI[:, :3], XI[:, 3:6])
    q = {name: XI[:, 6 + k] for k, name in enumerate(small_traj.dof_names[6:])}
    for link in tree.links:
        assert np.allclose(tree.link_pose(link, root, q), kin.frame_pose(XI, link), atol=1e-9), link


def test_stream_templates_give_the_library_bytes():
    """StreamTemplate patches stamps and float64 numbers into one library encoding per shape:
    the bytes must be the library's for every instant, both marker shapes (contact, lift-off)
    and messages with several stamps (one per marker / transform)."""
    from mcap_ros2._dynamic import serialize_dynamic

    from propcover.export.ros2_bag import MSGDEFS, StreamTemplate, _tf, contact_markers, marker_numbers

    rng = np.random.default_rng(3)
    enc = {t: serialize_dynamic(t, MSGDEFS[t])[t] for t in ("visualization_msgs/msg/MarkerArray",
                                                            "tf2_msgs/msg/TFMessage")}
    markers = StreamTemplate(enc["visualization_msgs/msg/MarkerArray"], lambda sec, nsec, f, shape: contact_markers(
        {"sec": sec, "nanosec": nsec}, None, None, None, shape, 0.05, points=f))
    links = [("world", "base_link"), ("base_link", "arm_link_1"), ("arm_link_1", "tool_link")]
    tfs = StreamTemplate(enc["tf2_msgs/msg/TFMessage"], lambda sec, nsec, f, shape: {"transforms": [
        _tf({"sec": sec, "nanosec": nsec}, a, b, f[7 * i:7 * i + 3], f[7 * i + 3:7 * i + 7])
        for i, (a, b) in enumerate(links)]})
    for k in range(40):
        sec, nsec = int(rng.integers(0, 2**31 - 1)), int(rng.integers(0, 10**9))
        p, sigma = rng.normal(size=3), rng.normal(size=3)
        q = Rotation.random(random_state=k).as_quat()
        contact = bool(k % 3)
        expected = enc["visualization_msgs/msg/MarkerArray"](
            contact_markers({"sec": sec, "nanosec": nsec}, p, sigma, q, contact, 0.05))
        assert markers.encode(sec, nsec, marker_numbers(p, sigma, q)[0], contact) == expected
        f = rng.normal(size=7 * len(links))
        expected = enc["tf2_msgs/msg/TFMessage"]({"transforms": [
            _tf({"sec": sec, "nanosec": nsec}, a, b, f[7 * i:7 * i + 3], f[7 * i + 3:7 * i + 7])
            for i, (a, b) in enumerate(links)]})
        assert tfs.encode(sec, nsec, f, None) == expected
    assert all(t is not None for t in markers.templates.values()) and set(markers.templates) == {True, False}


def test_stream_templates_encode_all_gives_the_per_message_bytes():
    """``encode_all`` (columns written into the tiled template) = ``encode`` message by message,
    for both marker shapes interleaved, and for a layout whose template is refused."""
    from mcap_ros2._dynamic import serialize_dynamic

    from propcover.export.ros2_bag import MSGDEFS, StreamTemplate, contact_markers

    enc = serialize_dynamic("visualization_msgs/msg/MarkerArray", MSGDEFS["visualization_msgs/msg/MarkerArray"])
    make = lambda sec, nsec, f, shape: contact_markers({"sec": sec, "nanosec": nsec}, None, None, None, shape,  # noqa: E731
                                                       0.05, points=f)
    rng = np.random.default_rng(5)
    n = 57
    sec, nsec = rng.integers(0, 2**31 - 1, n), rng.integers(0, 10**9, n)
    F, shapes = rng.normal(size=(n, 19)), [bool(k % 4) for k in range(n)]
    many = StreamTemplate(enc["visualization_msgs/msg/MarkerArray"], make).encode_all(sec, nsec, F, shapes)
    one = StreamTemplate(enc["visualization_msgs/msg/MarkerArray"], make)
    assert many == [one.encode(int(sec[k]), int(nsec[k]), F[k], shapes[k]) for k in range(n)]
    refused = StreamTemplate(enc["visualization_msgs/msg/MarkerArray"], make)
    refused.templates = {True: None, False: None}  # as for an ambiguous layout: the library encodes each
    assert refused.encode_all(sec, nsec, F, shapes) == many


@pytest.mark.parametrize("chunk_size", [1, 300, 4096, 1024 * 1024])
def test_add_messages_writes_the_library_file(chunk_size):
    """``add_messages`` (the bag's bulk writer) = ``Writer.add_message`` one by one, byte for byte:
    chunks closed at the same messages (from one per chunk to all in one), several channels
    interleaved, log times out of order across channels, a schema and metadata around them."""
    import io

    from mcap.writer import Writer

    from propcover.export.ros2_bag import add_messages

    rng = np.random.default_rng(11)
    n = 700
    cids = rng.integers(1, 4, n).tolist()
    seqs = rng.integers(0, 2**32, n).tolist()
    times = (10**18 + np.sort(rng.integers(0, 10**12, n)) + rng.integers(-5, 5, n)).tolist()
    datas = [rng.integers(0, 256, int(rng.integers(0, 90))).astype(np.uint8).tobytes() for _ in range(n)]

    def write(bulk: bool, chunked: bool = True) -> bytes:
        buf = io.BytesIO()
        w = Writer(buf, chunk_size=chunk_size, use_chunking=chunked)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("a/msg/B", "ros2msg", b"int32 x")
        for topic in ("/a", "/b", "/c"):
            w.register_channel(topic, "cdr", sid)
        w.add_message(2, log_time=5, data=b"first", publish_time=5, sequence=0)
        if bulk:
            if chunked:  # the bulk path proper: no library call per message
                w.add_message = lambda *a, **k: pytest.fail("add_messages fell back to Writer.add_message")
            add_messages(w, cids[:400], seqs[:400], times[:400], datas[:400])
            add_messages(w, cids[400:], seqs[400:], times[400:], datas[400:])
        else:
            for c, q, t, d in zip(cids, seqs, times, datas):
                w.add_message(c, log_time=t, data=d, publish_time=t, sequence=q)
        w.add_metadata("m", {"k": "v"})
        w.finish()
        return buf.getvalue()

    assert write(True) == write(False)
    assert write(True, chunked=False) == write(False, chunked=False)  # no chunks: the library's calls


def _read(f):
    """[(topic, log_time_ns, ros_msg)] in file order, {topic: schema}, {topic: channel}."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out, schemas, channels = [], {}, {}
    with open(f, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros in reader.iter_decoded_messages(log_time_order=False):
            out.append((channel.topic, message.log_time, ros))
            schemas[channel.topic], channels[channel.topic] = schema, channel
    return out, schemas, channels


def _simulation(traj, K: int = 20, rate_hz: float = 10.0) -> Simulation:
    """A synthetic closed-loop run of ``traj``: its ξ(t) at 10 Hz (every other instant on a 5 Hz
    t_u) plus noise, random rates, motor torques, thruster wrench and normal force."""
    rng = np.random.default_rng(11)
    t = np.arange(K) / rate_hz
    ref = np.stack([np.interp(t, traj.t, traj.xi[:, i]) for i in range(traj.xi.shape[1])], axis=1)
    n, m = ref.shape[1], ref.shape[1] - 6
    z3 = np.zeros((K, 3))
    return Simulation(
        method="synthetic", simulated=True, controller="pd", dof_names=list(traj.dof_names), floating_base=True,
        vehicle_frame="base_link", tool_frame="tool_link", rate_hz=rate_hz, t=t, xi=ref + 0.01 * rng.normal(size=(K, n)),
        xi_dot=rng.normal(size=(K, n)), xi_ref=ref, tool_p=z3, tool_axis=z3, tool_p_ref=z3,
        tool_pos_err_m=np.zeros(K), tool_ang_err_rad=np.zeros(K), planned_contact=np.zeros(K, np.int8),
        in_contact=(np.arange(K) % 3 == 0).astype(np.int8), normal_force_n=np.abs(rng.normal(size=K)) * 20.0,
        wrench=rng.normal(size=(K, 6)) * 50.0, joint_effort=rng.normal(size=(K, m)), obstacle_contacts=[],
        metrics={}, model_xml="<mujoco/>")


def test_the_simulated_states_stream_beside_the_plan(small_traj, uvms, tmp_path):
    """/sim/joint_states, /sim/tf (frames sim/…), /sim/wrench and /sim/contact_force at the
    simulation's own instants, the sim/ fixed joints on /tf_static, one time-ordered file."""
    sim = _simulation(small_traj)
    K = len(sim.t)
    f = write_mcap(small_traj, uvms, tmp_path / "sim.mcap", start_time_ns=START_NS, simulation=sim)
    out, schemas, channels = _read(f)
    by_topic: dict[str, list] = defaultdict(list)
    for topic, t, m in out:
        by_topic[topic].append((t, m))
    sim_types = {TOPIC_SIM_JOINT_STATES: "sensor_msgs/msg/JointState", TOPIC_SIM_TF: "tf2_msgs/msg/TFMessage",
                 TOPIC_SIM_WRENCH: "geometry_msgs/msg/WrenchStamped",
                 TOPIC_SIM_CONTACT_FORCE: "geometry_msgs/msg/WrenchStamped"}
    assert set(by_topic) == ONE_SHOT | STREAMS | set(SIM_TOPICS)
    expected = (START_NS + np.round(sim.t * 1e9).astype(np.int64)).tolist()
    for topic, mtype in sim_types.items():
        assert schemas[topic].name == mtype and CHANNELS[topic][0] == mtype
        assert channels[topic].metadata["offered_qos_profiles"] == qos_profile("volatile", 10)
        assert len(by_topic[topic]) == K, topic
        assert [t for t, _ in by_topic[topic]] == expected, topic
        for t, m in by_topic[topic]:
            stamps = [_ns(tf.header.stamp) for tf in m.transforms] if topic == TOPIC_SIM_TF else [_ns(m.header.stamp)]
            assert stamps == [t] * len(stamps), topic
    for topic in STREAMS:  # the plan's streams are untouched
        assert len(by_topic[topic]) == len(small_traj.t_u), topic

    js = [m for _, m in by_topic[TOPIC_SIM_JOINT_STATES]]
    assert all(list(m.name) == sim.arm_names for m in js)
    assert np.array_equal([m.position for m in js], sim.xi[:, 6:])
    assert np.array_equal([m.velocity for m in js], sim.xi_dot[:, 6:])
    assert np.array_equal([m.effort for m in js], sim.joint_effort)
    wr = [m for _, m in by_topic[TOPIC_SIM_WRENCH]]
    assert all(m.header.frame_id == "sim/base_link" for m in wr)
    assert np.array_equal([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z, m.wrench.torque.x,
                            m.wrench.torque.y, m.wrench.torque.z] for m in wr], sim.wrench)
    cf = [m for _, m in by_topic[TOPIC_SIM_CONTACT_FORCE]]
    assert all(m.header.frame_id == "sim/tool_link" for m in cf)
    assert np.array_equal([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z, m.wrench.torque.x,
                            m.wrench.torque.y, m.wrench.torque.z] for m in cf],
                          np.column_stack([sim.normal_force_n, np.zeros((K, 5))]))

    # the sim/ tree: /tf_static's sim/ fixed joints and /sim/tf's moving ones reach every link, and
    # compose the tool where pinocchio puts it for the simulated ξ
    tree = UrdfFrames.parse(uvms.urdf)
    (_, static), = by_topic[TOPIC_TF_STATIC]
    pairs = {(tf.header.frame_id, tf.child_frame_id) for tf in static.transforms}
    fixed = {(j.parent, j.child) for j in tree.joints if not j.moving}
    assert pairs == fixed | {(f"sim/{a}", f"sim/{b}") for a, b in fixed}
    moving = {("world", "sim/base_link")} | {(f"sim/{j.parent}", f"sim/{j.child}") for j in tree.joints if j.moving}
    for _, m in by_topic[TOPIC_SIM_TF]:
        assert {(tf.header.frame_id, tf.child_frame_id) for tf in m.transforms} == moving
    children = [c for _, c in pairs | moving if c.startswith("sim/")]
    assert len(children) == len(set(children)) and set(children) == {f"sim/{lk}" for lk in tree.links}
    p_ref, n_ref = Kinematics(uvms).tool_pose(sim.xi)
    for k, (_, m) in enumerate(by_topic[TOPIC_SIM_TF]):
        edges = {tf.child_frame_id: (tf.header.frame_id, _matrix(tf)) for tf in [*static.transforms, *m.transforms]}
        T, frame = np.eye(4), "sim/tool_link"
        while frame != "world":
            parent, M = edges[frame]
            T, frame = M @ T, parent
        assert np.allclose(T[:3, 3], p_ref[k], atol=1e-9) and np.allclose(T[:3, 0], n_ref[k], atol=1e-9)

    # one time-ordered file; at equal log times the plan's messages come first
    times = [t for _, t, _ in out]
    assert all(a <= b for a, b in zip(times, times[1:]))
    assert set(expected) & set((START_NS + np.round(small_traj.t_u * 1e9).astype(np.int64)).tolist())
    for ns in expected:
        at = [topic for topic, t, _ in out if t == ns and topic not in ONE_SHOT]
        first_sim = next(i for i, tp in enumerate(at) if tp in SIM_TOPICS)
        assert all(tp in SIM_TOPICS for tp in at[first_sim:]), at


def test_a_simulation_that_did_not_run_changes_no_byte(small_traj, uvms, tmp_path):
    for robot in (uvms, None):
        plain = write_mcap(small_traj, robot, tmp_path / "plain.mcap", start_time_ns=START_NS,
                           metadata={"propcover.verification": {"passed": "1"}})
        empty = write_mcap(small_traj, robot, tmp_path / "empty.mcap", start_time_ns=START_NS,
                           metadata={"propcover.verification": {"passed": "1"}}, simulation=Simulation.empty())
        assert plain.read_bytes() == empty.read_bytes()


def test_a_simulation_without_a_robot_and_a_wrong_shape(small_traj, tmp_path):
    """Without a URDF the sim/ tree is world → sim/<root> only; a misshapen array is refused by name."""
    sim = _simulation(small_traj)
    out, _, _ = _read(write_mcap(small_traj, None, tmp_path / "t.mcap", start_time_ns=0, simulation=sim))
    tfs = [m for topic, _, m in out if topic == TOPIC_SIM_TF]
    assert len(tfs) == len(sim.t)
    assert all([(tf.header.frame_id, tf.child_frame_id) for tf in m.transforms] == [("world", "sim/base_link")]
               for m in tfs)
    assert np.array_equal([[m.transforms[0].transform.translation.x, m.transforms[0].transform.translation.y,
                            m.transforms[0].transform.translation.z] for m in tfs], sim.xi[:, :3])
    sim.joint_effort = sim.joint_effort[:, :2]
    with pytest.raises(ValueError, match="joint_effort"):
        write_mcap(small_traj, None, tmp_path / "bad.mcap", start_time_ns=0, simulation=sim)
