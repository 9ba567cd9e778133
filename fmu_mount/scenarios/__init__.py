"""Scenario files: loading and strict validation (see docs/scenarios.md)."""
from .loader import KINDS, Scenario, ScenarioError, load_scenario, parse_scenario

__all__ = ["KINDS", "Scenario", "ScenarioError", "load_scenario", "parse_scenario"]
