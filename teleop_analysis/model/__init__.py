"""The paper's equations, once, as sympy: derived models here, as-printed transcriptions in `.printed`."""

from .kinematics import HeadingSolution, KinematicsModel, heading_solution, kinematics_model
from .symbols import SYMBOL_INFO, SymbolInfo

__all__ = ["KinematicsModel", "kinematics_model", "HeadingSolution", "heading_solution", "SYMBOL_INFO", "SymbolInfo"]
