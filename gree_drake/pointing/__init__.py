"""The GREE on a real antenna: a physical disturbance model (structural modes
under Davenport gusts, the gravity sag), the sensors a pointing loop can read,
fused readouts by Drake's Kalman tools, their scoring against the true
boresight, and the pointing study (docs/disturbance.md).
"""
from .wind import DAVENPORT_KAPPA, GustModel, davenport_psd, davenport_variance, gust_model
from .structure import (DEFAULT_MODES, STRUCTURE_OUTPUTS, AntennaDisturbance, StructuralMode,
                        StructureModel, ka_wind_deflection, structure_model)
from .boresight import Boresight, disturbance_diagram, gust_source, structure_system
from .sensors import EncoderParams, GreeNoise, GyroParams, gree_loop
from .truth import NOISES, PLANT_OUTPUTS, Plant, plant
from .fusion import READOUTS, FusedReadout, filter_model, fused_readout
from .scoring import (KA_CRITERIA, KA_PEAK_MDEG, KA_RMS_MDEG, KA_SOURCE_RMS_MDEG, ReadoutScore,
                      ka_limits, readout_diagram, readout_table, score, table_markdown,
                      within_ka)
from .robustness import (MODEL_ERRORS, SENSOR_RATIO_ERRORS, elevation_study, gyro_sensitivity,
                         lever_arm_sensitivity, model_error_study, seed_spread,
                         wilson_interval)
from .servo_study import PointingRun, PointingStudy, pointing_run, pointing_study

__all__ = ["Boresight", "disturbance_diagram", "gust_source", "structure_system",
           "DAVENPORT_KAPPA", "GustModel", "davenport_psd", "davenport_variance", "gust_model",
           "DEFAULT_MODES", "STRUCTURE_OUTPUTS", "AntennaDisturbance", "StructuralMode",
           "StructureModel", "ka_wind_deflection", "structure_model", "EncoderParams",
           "GreeNoise", "GyroParams", "gree_loop", "NOISES", "PLANT_OUTPUTS", "Plant", "plant",
           "READOUTS", "FusedReadout", "filter_model", "fused_readout", "KA_CRITERIA",
           "KA_PEAK_MDEG", "KA_RMS_MDEG", "KA_SOURCE_RMS_MDEG", "within_ka",
           "MODEL_ERRORS", "SENSOR_RATIO_ERRORS", "elevation_study", "gyro_sensitivity",
           "ReadoutScore", "ka_limits", "lever_arm_sensitivity", "model_error_study",
           "seed_spread", "wilson_interval",
           "readout_diagram", "readout_table", "score", "table_markdown", "PointingRun", "PointingStudy", "pointing_run",
           "pointing_study"]
