"""A vehicle's motion at a constant acceleration, shared by both engines.

x(t) = v t + a t^2 / 2 from the entry, v the entry speed (m/s) and a the acceleration (m/s^2,
negative when braking).  A braking vehicle stops after v / |a|, at v^2 / (2 |a|).
"""

from __future__ import annotations

import math


def travel_time_s(distance_m: float, speed_m_s: float, acceleration_m_s2: float) -> float:
    """The time to travel ``distance_m`` from the entry, s: D / v at a constant speed, else the
    root of v T + a T^2 / 2 = D, written 2 D / (v + sqrt(v^2 + 2 a D)) (no cancellation when a
    is small); inf when a braking vehicle stops first."""
    if acceleration_m_s2 == 0.0:
        return distance_m / speed_m_s
    disc = speed_m_s * speed_m_s + 2.0 * acceleration_m_s2 * distance_m
    if disc <= 0.0:
        return math.inf
    return 2.0 * distance_m / (speed_m_s + math.sqrt(disc))


def stopping_distance_m(speed_m_s: float, acceleration_m_s2: float) -> float:
    """How far past its entry a braking vehicle stops, m: v^2 / (2 |a|) (inf unless a < 0)."""
    if acceleration_m_s2 < 0.0:
        return speed_m_s**2 / (-2.0 * acceleration_m_s2)
    return math.inf
