"""The coverage check of the screwing study: each approach's sensor, S_p and the cell's guards on
the floor grid of `hrsf_drake.coverage`, from a study's models and a built approach Diagram.

`check_diagram_coverage` is the study's gate (called by `build_hrsf_screwing_diagram`, before any
simulation): the HRSF approaches (oracles and networks) need the camera's coverage with their own
largest S_p, the laser scanner its field's with its protective field distance S; no_safety and
safety_off need none.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from hrsf_drake import coverage
from hrsf_drake.diagrams.ssm_terms import hull_boxes


def _hull_rectangles(setup) -> np.ndarray:
    """The cuboid hull's x-y rectangles (K, 4) at samples of the whole path (cached on `setup`)."""
    cached = getattr(setup, "_coverage_hull", None)
    if cached is None:
        cached = setup._coverage_hull = hull_boxes(setup)[:, :4]
    return cached


def _grid(setup) -> coverage.FloorGrid:
    cell = setup.scenario.cell
    return coverage.FloorGrid.from_extent(cell.grid_extent, cell.grid_resolution)


def camera_area(setup) -> coverage.MonitoredArea:
    """The floor cells the cell's camera monitors (the perception's colour field of view)."""
    grid = _grid(setup)
    fov = setup.scenario.perception.fov_radians()
    return coverage.MonitoredArea(grid, coverage.camera_monitored(
        grid, setup.X_WC.GetAsMatrix4(), fov[0], fov[1]), "camera")


def scanner_area(setup, geometry) -> coverage.MonitoredArea:
    grid = _grid(setup)
    return coverage.MonitoredArea(grid, coverage.scanner_monitored(
        grid, geometry.origin_W, geometry.directions_W, geometry.field, geometry.static_range),
        "laser scanner")


def largest_protective_distance(parts) -> float | None:
    """The approach's largest S_p (m): over the separations its S_p distinguishes for the camera
    approaches, the protective field's S for the scanner; None for approaches without a sensor."""
    if parts.ssm_parameters is not None:
        return max(parts.ssm_parameters.terms(separation).total
                   for separation in (0.0, math.inf))
    geometry = parts.systems.get("scanner_geometry")
    return None if geometry is None else geometry.field_distance


def coverage_map(setup, parts, area=None) -> coverage.CoverageMap:
    """The coverage of one built approach Diagram (`HrsfScrewingDiagram`) in the study's cell;
    `area`: its sensor's monitored area where the caller has it already."""
    if area is None:
        area = parts.approach.monitored_area(setup, parts)
    s_p = largest_protective_distance(parts)
    return _map(setup, parts.method.name, area, 0.0 if s_p is None else s_p)


def _map(setup, approach: str, area, protective_distance: float) -> coverage.CoverageMap:
    grid = _grid(setup)
    scenario = setup.scenario
    guarded = coverage.guard_cells(grid, scenario.cell.guards)
    hull = coverage.rectangles_cells(grid, _hull_rectangles(setup))
    distance = getattr(setup, "_coverage_distance", None)
    if distance is None:
        distance = setup._coverage_distance = coverage.walking_distance(grid, hull, guarded)
    return coverage.CoverageMap(
        approach=approach, grid=grid, monitored=area, guarded=guarded, hull=hull,
        hull_distance=distance, protective_distance=protective_distance,
        spots=worker_spots(scenario.human),
        guards=[(tuple(g.start), tuple(g.end)) for g in scenario.cell.guards])


def worker_spots(human) -> dict[str, tuple[float, float]]:
    """The worker's scripted spots in the order walked: the three-phase script's, or an adversarial
    worker's start and (open loop) target."""
    adversary = human.adversary
    if adversary is None:
        return {name: tuple(getattr(human, name))
                for name in ("start", "work_spot", "cooperation_spot")}
    spots = {"adversary.start": tuple(adversary.start)}
    if not adversary.closed_loop:
        spots["adversary.target"] = tuple(adversary.target)
    return spots


def camera_presence_area(setup, approach: str, ssm_parameters) -> coverage.MonitoredArea:
    """The presence tracker's zone for a camera approach with these S_p parameters
    (`CoverageMap.presence_area`): the camera's monitored floor, the guards and the blind pockets
    that lead into S_p."""
    s_p = max(ssm_parameters.terms(separation).total for separation in (0.0, math.inf))
    return _map(setup, approach, camera_area(setup), s_p).presence_area()


def check_diagram_coverage(setup, parts) -> None:
    """Raises CoverageError where the approach's worker can reach its S_p envelope unseen (a
    warning instead with `cell.enforce_coverage: false`)."""
    area = parts.approach.monitored_area(setup, parts)
    if area is None:
        return  # no sensor: nothing to cover
    try:
        coverage.check_coverage(coverage_map(setup, parts, area))
    except coverage.CoverageError as e:
        if setup.scenario.cell.enforce_coverage:
            raise
        warnings.warn(f"cell.enforce_coverage is false, running anyway: {e}", stacklevel=2)
