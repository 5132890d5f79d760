"""Small hand-written URDF texts: a link with a uniform inertia, a joint, a robot of parts, a
two-joint chain and a chain whose second joint mimics the first."""
from __future__ import annotations

INERTIAL = '<inertial><mass value="{m}"/><inertia ixx="{i}" ixy="0" ixz="0" iyy="{i}" iyz="0" izz="{i}"/></inertial>'


def link(name, m=1.0, i=0.01, extra=""):
    return f'<link name="{name}">{INERTIAL.format(m=m, i=i)}{extra}</link>'


def joint(name, parent, child, type="revolute", xyz="0 0 0.5", axis="0 0 1", extra=""):
    return (f'<joint name="{name}" type="{type}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>{extra}</joint>')


def urdf(*parts, name="r"):
    return '<?xml version="1.0"?>\n<robot name="%s">\n%s\n</robot>\n' % (name, "\n".join(parts))


def chain():
    return [link("base"), link("a"), link("b"), joint("j1", "base", "a"), joint("j2", "a", "b")]


def mimic_parts(extra='<mimic joint="j1" multiplier="-2" offset="0.1"/>'):
    return [link("base"), link("a"), link("b"), joint("j1", "base", "a"),
            joint("j2", "a", "b", xyz="1 0 0", extra=extra)]
