"""Fig. 7's boxes and their inputs, each a scalar-convertible Drake ``LeafSystem``."""
from .accelerometer import Accelerometer, Accelerometer_
from .bearing import BearingFriction, BearingFriction_, hysteresis_loop
from .friction import make_friction
from .motor import Motor, Motor_
from .mount import MountKinematics, MountKinematics_
from .rotor import Rotor, Rotor_
from .sources import ElevationInput, ElevationSource, ElevationSource_

__all__ = ["Accelerometer", "Accelerometer_", "BearingFriction", "BearingFriction_",
           "hysteresis_loop", "make_friction", "Motor", "Motor_", "MountKinematics",
           "MountKinematics_",
           "Rotor", "Rotor_", "ElevationInput", "ElevationSource", "ElevationSource_"]
