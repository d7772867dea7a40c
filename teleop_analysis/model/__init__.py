"""The paper's equations, once, as sympy: derived models here, as-printed transcriptions in `.printed`."""

from .kinematics import HeadingSolution, KinematicsModel, heading_solution, kinematics_model
from .symbols import SYMBOL_INFO, SymbolInfo
from .bounded_velocity import BoundedVelocityModel, bounded_velocity_model
from .formation import FormationModel, FormationShape, formation_model
from .master import MasterModel, master_model
from .potential import PotentialModel, potential_model

__all__ = ["KinematicsModel", "kinematics_model", "HeadingSolution", "heading_solution", "SYMBOL_INFO", "SymbolInfo"]
__all__ += ["BoundedVelocityModel", "bounded_velocity_model", "FormationModel", "FormationShape", "formation_model",
            "MasterModel", "master_model", "PotentialModel", "potential_model"]
from .lyapunov import LyapunovKrasovskii, lyapunov_krasovskii

__all__ += ["LyapunovKrasovskii", "lyapunov_krasovskii"]
