from __future__ import annotations

import numpy as np
import pytest

from petrikit.cli import main
from petrikit.errors import InterchangeError
from petrikit.io.bag import load_bag, parse_component_spec


def write_bag(path, *, arm_rate=50.0, hand_rate=20.0, seconds=3.0):
    """A real ROS 2 bag: the arm's position (geometry_msgs/Point) and a finger joint
    (sensor_msgs/JointState), on their own clocks."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    Point = ts.types["geometry_msgs/msg/Point"]
    JointState = ts.types["sensor_msgs/msg/JointState"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    with Writer(path, version=8) as writer:
        arm = writer.add_connection("/arm/position", Point.__msgtype__, typestore=ts)
        hand = writer.add_connection("/hand/joints", JointState.__msgtype__, typestore=ts)
        for t in np.arange(0.0, seconds, 1.0 / arm_rate):
            x = float(np.interp(t, [0, 0.5, 1.5, 3], [0, 0, 1, 1]))
            writer.write(arm, int(t * 1e9), ts.serialize_cdr(Point(x=x, y=0.5 * x, z=0.0),
                                                            Point.__msgtype__))
        for t in np.arange(0.0, seconds, 1.0 / hand_rate):
            q = float(np.interp(t, [0, 1.8, 2.1, 2.4, 3], [0, 0, 1, 0, 0]))
            msg = JointState(header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""),
                             name=["index"], position=np.array([q]),
                             velocity=np.array([0.0]), effort=np.array([0.0]))
            writer.write(hand, int(t * 1e9), ts.serialize_cdr(msg, JointState.__msgtype__))


COMPONENTS = {"arm": ("/arm/position", ["x", "y"]), "finger": ("/hand/joints", ["position[0]"])}


def test_a_ros2_bag_is_a_demonstration(tmp_path):
    bag = tmp_path / "demo_bag"
    write_bag(bag)
    demo = load_bag(bag, COMPONENTS)
    assert demo.components["arm"].shape[1] == 2
    assert demo.components["finger"].shape[1] == 1
    assert demo.times[0] == 0.0
    assert np.diff(demo.times).min() > 0
    assert demo.components["arm"][-1, 0] == pytest.approx(1.0)
    assert demo.components["finger"].max() == pytest.approx(1.0)


def test_learn_from_a_bag_on_the_command_line(tmp_path, capsys):
    bag = tmp_path / "demo_bag"
    write_bag(bag)
    task = tmp_path / "task.pn"
    assert main(["learn", str(bag), "--component", "arm=/arm/position:x,y",
                 "--component", "finger=/hand/joints:position[0]", "-o", str(task)]) == 0
    text = task.read_text()
    assert 'component = "arm"' in text
    assert 'component = "finger"' in text
    assert main(["play", str(task)]) == 0


def test_several_bags_merge_into_one_net(tmp_path, capsys):
    bags = []
    for k in range(3):
        bags.append(str(tmp_path / f"take{k}"))
        write_bag(bags[-1], seconds=3.0 + 0.1 * k)
    assert main(["learn", *bags, "--component", "arm=/arm/position:x,y",
                 "--component", "finger=/hand/joints:position[0]", "-o",
                 str(tmp_path / "task.pn")]) == 0
    assert "3 demonstrations merged" in capsys.readouterr().err
    assert main(["play", str(tmp_path / "task.pn")]) == 0


@pytest.mark.parametrize(("components", "message"), [
    ({"arm": ("/nope", ["x"])}, "no topic '/nope'"),
    ({"arm": ("/arm/position", ["w"])}, "has no field 'w'"),
    ({"arm": ("/hand/joints", ["name"])}, "is not a number"),
    ({}, "name at least one component"),
])
def test_bad_bag_requests_are_named(tmp_path, components, message):
    bag = tmp_path / "demo_bag"
    write_bag(bag)
    with pytest.raises(InterchangeError, match=message):
        load_bag(bag, components)


def test_component_specs():
    assert parse_component_spec("arm=/a/b:x,y") == ("arm", "/a/b", ["x", "y"])
    with pytest.raises(InterchangeError, match="COMPONENT=TOPIC:FIELD"):
        parse_component_spec("arm:/a")
    with pytest.raises(InterchangeError, match="no such bag"):
        load_bag("/nonexistent.bag", COMPONENTS)


@pytest.mark.parametrize("path", ["__init__.__globals__", "__class__", "x.__class__",
                                  "__dict__", "_private", "x.real"])
def test_field_paths_reach_only_the_messages_own_fields(tmp_path, path):
    bag = tmp_path / "demo_bag"
    write_bag(bag)
    with pytest.raises(InterchangeError) as err:
        load_bag(bag, {"arm": ("/arm/position", [path])})
    message = str(err.value)
    assert "has no field" in message or "is not a number" in message
    assert "__builtins__" not in message
    assert "module" not in message
    assert len(message) < 300


@pytest.mark.parametrize("rate", ["0", "nan", "inf", "-5", "1e12"])
def test_a_rate_that_is_not_a_usable_sampling_rate_is_refused(tmp_path, capsys, rate):
    bag = tmp_path / "demo_bag"
    write_bag(bag)
    assert main(["learn", str(bag), "--component", "arm=/arm/position:x,y",
                 "--rate", rate]) == 2
    err = capsys.readouterr().err
    assert "rate" in err
    assert "Traceback" not in err
