"""The logs people have: ROS 1 and ROS 2 bags of sensor_msgs/Imu (written here with
rosbags, no ROS install) and PX4 ULogs (written here byte by byte from the ULog format's
definition: a 16-byte header, a format message, a subscription, data messages), read back
to the samples that were written, their rate from the stamps, a missing message a gap."""

import struct

import numpy as np
import pytest

from inspro import allan

RATE = 200.0


def _samples(n=400, seed=3):
    rng = np.random.default_rng(seed)
    w = 1e-3 * rng.standard_normal((n, 3))  # rad/s
    a = np.array([0.0, 0.0, 9.81]) + 1e-2 * rng.standard_normal((n, 3))  # m/s^2
    t = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * round(1e9 / RATE)  # ns
    return t, w, a


def _write_bag(path, version, t, w, a, topics=("/imu/data",), skip=()):
    from rosbags.typesys import Stores, get_typestore

    if version == 1:
        from rosbags.rosbag1 import Writer

        store = get_typestore(Stores.ROS1_NOETIC)
        writer = Writer(path)
    else:
        from rosbags.rosbag2 import Writer

        store = get_typestore(Stores.ROS2_HUMBLE)
        writer = Writer(path, version=9)
    Imu = store.types["sensor_msgs/msg/Imu"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    Vec = store.types["geometry_msgs/msg/Vector3"]
    Quat = store.types["geometry_msgs/msg/Quaternion"]
    cov = np.zeros(9)
    with writer:
        conns = [writer.add_connection(tp, Imu.__msgtype__, typestore=store) for tp in topics]
        for k, tk in enumerate(t):
            if k in skip:
                continue
            sec, nanosec = divmod(int(tk), 1_000_000_000)
            stamp = Time(sec=sec, nanosec=nanosec)
            header = (
                Header(seq=k, stamp=stamp, frame_id="imu")
                if version == 1
                else Header(stamp=stamp, frame_id="imu")
            )
            msg = Imu(
                header=header, orientation=Quat(x=0, y=0, z=0, w=1),
                orientation_covariance=cov, angular_velocity=Vec(x=w[k, 0], y=w[k, 1], z=w[k, 2]),
                angular_velocity_covariance=cov,
                linear_acceleration=Vec(x=a[k, 0], y=a[k, 1], z=a[k, 2]),
                linear_acceleration_covariance=cov,
            )  # fmt: skip
            raw = (store.serialize_ros1 if version == 1 else store.serialize_cdr)(
                msg, Imu.__msgtype__
            )
            for c in conns:
                writer.write(c, int(tk), raw)


@pytest.mark.parametrize("version", [1, 2])
def test_a_ros_bag_reads_back_the_imu_samples_at_their_rate_with_a_gap(tmp_path, version):
    t, w, a = _samples()
    path = tmp_path / ("imu.bag" if version == 1 else "imu_bag")
    _write_bag(path, version, t, w, a, skip=(100,))
    log = allan.read_log(path)
    assert log.axes == ("gx", "gy", "gz", "ax", "ay", "az")
    assert log.rate_hz == pytest.approx(RATE, rel=1e-9) and log.kind("gx") == "gyro"
    assert log.data.shape == (400, 6) and np.all(np.isnan(log.data[100]))
    keep = np.arange(400) != 100
    np.testing.assert_allclose(log.data[keep, :3], w[keep], rtol=0, atol=0)
    np.testing.assert_allclose(log.data[keep, 3:], a[keep], rtol=0, atol=0)
    adev = allan.deviation(log.data, log.rate_hz, axes=log.axes)
    assert adev.gaps == (1,) * 6


def test_a_bag_with_several_imu_topics_needs_one_named(tmp_path):
    t, w, a = _samples(50)
    path = tmp_path / "two"
    _write_bag(path, 2, t, w, a, topics=("/imu/a", "/imu/b"))
    with pytest.raises(ValueError, match=r"several Imu topics \(/imu/a, /imu/b\)"):
        allan.read_log(path)
    log = allan.read_log(path, topic="/imu/b")
    np.testing.assert_array_equal(log.data[:, :3], w)
    with pytest.raises(ValueError, match="topic '/imu/c' is not an Imu topic"):
        allan.read_log(path, topic="/imu/c")


def _ulog_message(kind, payload):
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _ulog_start(t0_us):
    """The 16-byte header and the flag-bits message (nothing set)."""
    out = b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", int(t0_us))
    return out + _ulog_message("B", bytes(8) + bytes(8) + bytes(24))


def _ulog(path, t_us, w, a):
    """A ULog of sensor_combined (timestamp, gyro_rad[3], accelerometer_m_s2[3])."""
    fmt = b"sensor_combined:uint64_t timestamp;float[3] gyro_rad;float[3] accelerometer_m_s2;"
    out = _ulog_start(t_us[0]) + _ulog_message("F", fmt)
    out += _ulog_message("A", struct.pack("<BH", 0, 7) + b"sensor_combined")
    for tk, wk, ak in zip(t_us, w, a, strict=True):
        out += _ulog_message("D", struct.pack("<HQ6f", 7, int(tk), *wk, *ak))
    path.write_bytes(out)


def _ulog_split(path, gyro, accel):
    """A ULog of newer PX4 firmware: sensor_gyro and sensor_accel, each (timestamp,
    timestamp_sample, device_id, x, y, z) at its own stamps; ``gyro`` / ``accel`` are
    (t_us, xyz) pairs."""
    out = _ulog_start(min(gyro[0][0], accel[0][0]))
    for name in (b"sensor_gyro", b"sensor_accel"):
        fields = b"uint64_t timestamp;uint64_t timestamp_sample;uint32_t device_id;float x;float y;float z;"
        out += _ulog_message("F", name + b":" + fields)
    for msg_id, name in ((1, b"sensor_gyro"), (2, b"sensor_accel")):
        out += _ulog_message("A", struct.pack("<BH", 0, msg_id) + name)
    for msg_id, (t_us, xyz) in ((1, gyro), (2, accel)):
        for tk, v in zip(t_us, xyz, strict=True):  # sampled 200 us before it is published
            out += _ulog_message("D", struct.pack("<HQQI3f", msg_id, int(tk) + 200, int(tk), 7, *v))
    path.write_bytes(out)


def test_a_px4_ulog_reads_back_sensor_combined_at_its_rate():
    t, w, a = _samples(300)
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "flight.ulg"
        t_us = (t - t[0]) // 1000 + 5_000_000
        _ulog(path, t_us, w, a)
        log = allan.read_log(path)
    assert log.rate_hz == pytest.approx(RATE, rel=1e-9)
    np.testing.assert_allclose(log.data[:, :3], w.astype(np.float32), rtol=0, atol=0)
    np.testing.assert_allclose(log.data[:, 3:], a.astype(np.float32), rtol=0, atol=0)


def test_a_px4_ulog_of_separate_gyro_and_accel_topics(tmp_path):
    """Sampled together: the six axes at the gyro's timestamp_sample; at other rates the
    reader asks for one and reads the one named; a topic it does not have is refused."""
    t, w, a = _samples(300)
    t_us = (t - t[0]) // 1000 + 5_000_000
    together = tmp_path / "together.ulg"
    _ulog_split(together, (t_us, w), (t_us, a))
    log = allan.read_log(together)
    assert log.axes == ("gx", "gy", "gz", "ax", "ay", "az")
    assert log.rate_hz == pytest.approx(RATE, rel=1e-9)
    np.testing.assert_array_equal(log.data, np.hstack([w, a]).astype(np.float32))
    apart = tmp_path / "apart.ulg"
    _ulog_split(apart, (t_us, w), (t_us[::2], a[::2]))
    with pytest.raises(ValueError, match=r"sensor_gyro \(200 Hz, 300 samples\) and sensor_accel "
                       r"\(100 Hz, 150\) are not sampled together: read one"):  # fmt: skip
        allan.read_log(apart)
    accel = allan.read_log(apart, topic="sensor_accel")
    assert accel.axes == ("ax", "ay", "az") and accel.rate_hz == pytest.approx(RATE / 2)
    np.testing.assert_array_equal(accel.data, a[::2].astype(np.float32))
    with pytest.raises(ValueError, match=r"no sensor_gyro:1 in this ULog \(its IMU topics: "
                       r"sensor_accel:0, sensor_gyro:0\)"):  # fmt: skip
        allan.read_log(apart, topic="sensor_gyro:1")
    with pytest.raises(ValueError, match="topic 'imu' is not a ULog IMU topic"):
        allan.read_log(apart, topic="imu")


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("x.ulg", b"not a ulog", "not a readable ULog"),
        ("x.bag", b"not a bag", "not a readable ROS bag"),
    ],
)
def test_a_file_that_is_not_what_its_name_says_is_refused_naming_it(tmp_path, name, content, match):
    (tmp_path / name).write_bytes(content)
    with pytest.raises(ValueError, match=match):
        allan.read_log(tmp_path / name)
