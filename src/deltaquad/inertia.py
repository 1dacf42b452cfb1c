"""Mass properties of the Delta arm (thesis table 3.1) and of the serial arm used for the
comparison of thesis 6.1.4. SI units; a unit and a source on every field.

The thesis gives no numbers for these; every default is assumed and says why. The
reference values describe the prototype of thesis 2.1/2.2: three Dynamixel RX-24F
servos (datasheet: 67 g, 35.6 x 50.6 x 35.5 mm) on the base plate, light carbon/aluminium
upper arms, carbon parallelograms with flexure joints, a small gripper on the platform
and the 25 g payload of the thesis' experiments (thesis 6.1.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import _core
from .params import check_finite, check_finite_positive, fail, param

#: RX-24F servo: datasheet mass [kg] and case size [m] (35.6 x 50.6 x 35.5 mm).
RX24F_MASS = 0.067
RX24F_SIZE = (0.0356, 0.0506, 0.0355)


def _check_nonneg(obj, name: str) -> float:
    v = check_finite(obj, name)
    if v < 0:
        raise fail(obj, name, getattr(obj, name), ">= 0")
    return v


def _vec3(obj, name: str) -> tuple[float, float, float]:
    value = getattr(obj, name)
    try:
        t = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        raise fail(obj, name, value, "a sequence of 3 real numbers") from None
    if len(t) != 3 or not all(math.isfinite(x) for x in t):
        raise fail(obj, name, value, "3 finite numbers")
    object.__setattr__(obj, name, t)
    return t


@dataclass(frozen=True)
class DeltaInertia:
    """Mass properties of the moving parts of the Delta (thesis table 3.1, eq. 3.7-3.8).

    The upper arm is assumed symmetric about its plane of motion, so its hinge axis is a
    principal axis at the hinge and ``upper_arm_inertia`` is all the dynamics needs of it.
    The lower link (one whole parallelogram, both rods) is a thin link of inertia
    ``lower_link_inertia`` about any axis through its centre normal to it, centre halfway
    along the link; the thesis lumps half of its mass at each end (m_2 = mass / 2).
    The actuator housings sit on the base (part of the airframe, not moving).
    """

    upper_arm_mass: float = param(0.015, "kg", "assumed: RX-24F horn ~3 g + 100 mm carbon tube ~8 g + elbow bar ~4 g")
    upper_arm_com: float = param(0.053, "m", "assumed: (8 g x 50 mm + 4 g x 100 mm) / 15 g, distance from the actuated axis")
    upper_arm_inertia: float = param(6.8e-5, "kg m^2", "assumed: about the actuated axis, tube m L^2/3 + elbow bar m L^2")
    lower_link_mass: float = param(0.010, "kg", "assumed: two carbon rods of 200 mm with flexure ends, whole parallelogram")
    lower_link_inertia: float = param(
        3.3333e-5, "kg m^2", "assumed: thin uniform rods, m l^2/12 with l = 0.20 m, about the link centre, normal to it")
    platform_mass: float = param(0.030, "kg", "assumed: platform plate and small gripper")
    payload_mass: float = param(0.025, "kg", "thesis 6.1.2: 25 g payload")
    payload_offset: tuple = param((0.0, 0.0, 0.0), "m", "assumed: payload centre at the platform centre (frame D axes)")
    actuator_mass: float = param(RX24F_MASS, "kg", "RX-24F datasheet: 67 g; on the base, part of the airframe")

    def __post_init__(self) -> None:
        check_finite_positive(self, "upper_arm_mass")
        check_finite_positive(self, "upper_arm_com")
        i1 = check_finite_positive(self, "upper_arm_inertia")
        # I1 about the axis >= m1 l1c^2 (parallel-axis theorem, inertia about the CoM >= 0)
        floor = self.upper_arm_mass * self.upper_arm_com**2
        if i1 < floor:
            raise fail(self, "upper_arm_inertia", self.upper_arm_inertia,
                       f">= upper_arm_mass * upper_arm_com^2 = {floor:.6g} kg m^2")
        check_finite_positive(self, "lower_link_mass")
        _check_nonneg(self, "lower_link_inertia")
        check_finite_positive(self, "platform_mass")
        _check_nonneg(self, "payload_mass")
        _vec3(self, "payload_offset")
        _check_nonneg(self, "actuator_mass")

    @property
    def native(self) -> _core.DeltaInertia:
        """The core struct, built on first use and cached."""
        native = self.__dict__.get("_native")
        if native is None:
            native = _core.DeltaInertia()
            for name in ("upper_arm_mass", "upper_arm_com", "upper_arm_inertia", "lower_link_mass",
                         "lower_link_inertia", "platform_mass", "payload_mass"):
                setattr(native, name, float(getattr(self, name)))
            native.payload_offset = list(self.payload_offset)
            object.__setattr__(self, "_native", native)
        return native

    @property
    def moving_mass(self) -> float:
        """Mass of every moving part: 3 upper arms, 3 lower links, platform, payload [kg]."""
        return 3 * (self.upper_arm_mass + self.lower_link_mass) + self.platform_mass + self.payload_mass


def _box_inertia(m: float, size) -> tuple[float, float, float]:
    a, b, c = size
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


@dataclass(frozen=True)
class SerialArm:
    """A standard 3-DoF articulated arm with the Delta's actuators and reach (thesis 6.1.4).

    Joint 1 yaws link 1 (turntable) about +z of D at the D origin; joint 2 (shoulder)
    turns link 2 about link 1's y axis at (0, 0, -shoulder_drop); joint 3 (elbow) turns
    link 3 about link 2's y axis at (upper_link, 0, 0) of link 2; the tool point is at
    (fore_link, 0, 0) of link 3. q = 0: both links horizontal along +x; positive q2, q3
    turn the links down (the Delta's sign). Link k's mass properties are given in its own
    frame: ``link_com[k]`` the centre of mass, ``link_inertia[k]`` the principal moments
    about it along the link frame's axes. The payload is a point mass at the tool point.
    Build the reference arm with :meth:`reference`.
    """

    shoulder_drop: float = param(0.03, "m", "assumed: turntable plus shoulder servo height below the base")
    upper_link: float = param(0.13, "m", "assumed: with fore_link and shoulder_drop, the Delta's 0.29 m reach below the base")
    fore_link: float = param(0.13, "m", "assumed: as upper_link")
    link_mass: tuple | None = param(None, "kg", "None: from components, see SerialArm.reference()")
    link_com: tuple | None = param(None, "m", "None: from components, see SerialArm.reference()")
    link_inertia: tuple | None = param(None, "kg m^2", "None: from components, see SerialArm.reference()")
    payload_mass: float = param(0.025, "kg", "thesis 6.1.2: 25 g payload")

    def __post_init__(self) -> None:
        for name in ("shoulder_drop", "upper_link", "fore_link"):
            check_finite_positive(self, name)
        _check_nonneg(self, "payload_mass")
        if self.link_mass is None or self.link_com is None or self.link_inertia is None:
            ref = serial_links(DeltaInertia(), self.shoulder_drop, self.upper_link, self.fore_link)
            for name, value in zip(("link_mass", "link_com", "link_inertia"), ref):
                if getattr(self, name) is None:
                    object.__setattr__(self, name, value)
        try:
            mass = tuple(float(x) for x in self.link_mass)
            com = tuple(tuple(float(c) for c in row) for row in self.link_com)
            inertia = tuple(tuple(float(c) for c in row) for row in self.link_inertia)
        except (TypeError, ValueError):
            raise fail(self, "link_mass", self.link_mass, "3 masses, 3x3 com, 3x3 inertia") from None
        if len(mass) != 3 or not all(math.isfinite(x) and x > 0 for x in mass):
            raise fail(self, "link_mass", self.link_mass, "3 finite masses > 0")
        if len(com) != 3 or any(len(r) != 3 or not all(map(math.isfinite, r)) for r in com):
            raise fail(self, "link_com", self.link_com, "3 rows of 3 finite numbers")
        if len(inertia) != 3 or any(len(r) != 3 or not all(math.isfinite(x) and x > 0 for x in r)
                                    for r in inertia):
            raise fail(self, "link_inertia", self.link_inertia, "3 rows of 3 finite moments > 0")
        for k, (a, b, c) in enumerate(inertia):
            if a + b < c or b + c < a or a + c < b:
                raise fail(self, "link_inertia", self.link_inertia,
                           f"principal moments obeying the triangle inequality (link {k + 1})")
        object.__setattr__(self, "link_mass", mass)
        object.__setattr__(self, "link_com", com)
        object.__setattr__(self, "link_inertia", inertia)

    @property
    def native(self) -> _core.SerialArmParams:
        """The core struct, built on first use and cached."""
        native = self.__dict__.get("_native")
        if native is None:
            native = _core.SerialArmParams()
            native.shoulder_drop = float(self.shoulder_drop)
            native.upper_link = float(self.upper_link)
            native.fore_link = float(self.fore_link)
            native.payload_mass = float(self.payload_mass)
            native.link_mass = list(self.link_mass)
            native.link_com = [list(r) for r in self.link_com]
            native.link_inertia = [list(r) for r in self.link_inertia]
            object.__setattr__(self, "_native", native)
        return native

    @property
    def reach(self) -> float:
        """Deepest point straight below the base, shoulder_drop + upper_link + fore_link [m]."""
        return self.shoulder_drop + self.upper_link + self.fore_link

    @classmethod
    def reference(cls, delta: DeltaInertia | None = None, *, shoulder_drop: float = 0.03,
                  upper_link: float = 0.13, fore_link: float = 0.13, **components: float) -> "SerialArm":
        """The serial arm of thesis 6.1.4 built from components (see :func:`serial_links`)
        with the Delta's actuators, gripper and payload taken from ``delta``."""
        d = delta if delta is not None else DeltaInertia()
        mass, com, inertia = serial_links(d, shoulder_drop, upper_link, fore_link, **components)
        return cls(shoulder_drop=shoulder_drop, upper_link=upper_link, fore_link=fore_link,
                   link_mass=mass, link_com=com, link_inertia=inertia, payload_mass=d.payload_mass)


def serial_links(d: DeltaInertia, shoulder_drop: float, upper_link: float, fore_link: float, *,
                 turntable_mass: float = 0.010, upper_tube_mass: float = 0.015,
                 fore_tube_mass: float = 0.010):
    """Link masses [kg], centres of mass [m] and principal inertias [kg m^2] of the serial arm.

    Link 1: the shoulder servo on the yaw axis, centred at z = -shoulder_drop, plus a
    turntable bracket ``turntable_mass`` (assumed 10 g, a 30 mm plate). Link 2: a tube
    ``upper_tube_mass`` (assumed 15 g, as the Delta's upper arm) and the elbow servo centred
    at the elbow. Link 3: a tube ``fore_tube_mass`` (assumed 10 g, as a Delta lower link) and
    the gripper (the Delta's ``platform_mass``, a 20 mm cube) at the tool point. Servos are
    boxes of the RX-24F's size with the Delta's ``actuator_mass``; tubes are thin rods.
    """
    ms = d.actuator_mass
    box = _box_inertia(ms, RX24F_SIZE)
    m1 = ms + turntable_mass
    tt = turntable_mass * 0.03**2 / 12
    l1 = (box[0] + tt, box[1] + tt, box[2] + 2 * tt)
    c1 = (0.0, 0.0, -shoulder_drop)
    m2 = upper_tube_mass + ms
    x2 = (upper_tube_mass * upper_link / 2 + ms * upper_link) / m2
    rod2 = upper_tube_mass * upper_link**2 / 12
    par2 = upper_tube_mass * (upper_link / 2 - x2) ** 2 + ms * (upper_link - x2) ** 2
    l2 = (box[0], box[1] + rod2 + par2, box[2] + rod2 + par2)
    mg = d.platform_mass
    m3 = fore_tube_mass + mg
    x3 = (fore_tube_mass * fore_link / 2 + mg * fore_link) / m3
    rod3 = fore_tube_mass * fore_link**2 / 12
    par3 = fore_tube_mass * (fore_link / 2 - x3) ** 2 + mg * (fore_link - x3) ** 2
    gr = mg * 0.02**2 / 6
    l3 = (gr, gr + rod3 + par3, gr + rod3 + par3)
    return (m1, m2, m3), (c1, (x2, 0.0, 0.0), (x3, 0.0, 0.0)), (l1, l2, l3)
