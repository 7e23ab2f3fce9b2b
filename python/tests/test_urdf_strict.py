"""Strict URDF loading through the Python API (issue 13 item 1): what the Rust reader refuses
reaches Python as spacearm.ModelError naming the joint, the attribute and the text; oversized
text is a MemoryError."""

import pytest

import spacearm

LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="2"/>'


def robot(joint_body: str, kind: str = "revolute") -> str:
    return (
        '<robot name="r"><link name="base"/><link name="arm"><inertial><mass value="2"/>'
        '<inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/></inertial></link>'
        f'<joint name="j" type="{kind}"><parent link="base"/><child link="arm"/>{joint_body}</joint></robot>'
    )


def test_the_base_document_loads():
    assert spacearm.Robot.from_urdf_string(robot(f'<axis xyz="0 0 1"/>{LIMIT}')).nq == 1


@pytest.mark.parametrize(
    "body, words",
    [
        (f'<origin xyz="0.3 0,5 0.2 0.7"/><axis xyz="0 0 1"/>{LIMIT}', ["joint 'j' <origin>", "xyz", "0.3 0,5 0.2 0.7"]),
        (f'<axis xyz="0 0 junk 1"/>{LIMIT}', ["joint 'j' <axis>", "0 0 junk 1"]),
        (f'<axis xyz="0 0 1"/>{LIMIT}<mimic joint="x"/>', ["joint 'j' has <mimic> (coupled joints are not supported)"]),
        ('<axis xyz="0 0 1"/>', ["joint 'j'", "no <limit>"]),
    ],
)
def test_silently_altered_values_are_errors(body, words):
    with pytest.raises(spacearm.ModelError) as e:
        spacearm.Robot.from_urdf_string(robot(body))
    for w in words:
        assert w in str(e.value)


def test_inertia_overflow_is_refused():
    xml = robot(f'<axis xyz="0 0 1"/>{LIMIT}').replace('ixx="0.1"', 'ixx="1e308"').replace('iyy="0.2"', 'iyy="1e308"').replace('izz="0.2"', 'izz="-1e308"')
    with pytest.raises(spacearm.ModelError, match="arm"):
        spacearm.Robot.from_urdf_string(xml)


def test_dtd_is_refused():
    with pytest.raises(spacearm.ModelError, match="DTD"):
        spacearm.Robot.from_urdf_string('<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>' + robot(f'<axis xyz="0 0 1"/>{LIMIT}'))


def test_oversized_text_is_a_memory_error():
    with pytest.raises(MemoryError):
        spacearm.Robot.from_urdf_string(robot(f'<axis xyz="0 0 1"/>{LIMIT}') + " " * (64 << 20))
