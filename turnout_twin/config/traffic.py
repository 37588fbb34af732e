"""A traffic mix: train types with consists, frequencies and speeds, and the crossing-dip spread."""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ConfigError
from .paths import bundled_names, config_path, display_name
from .schema import Node, load_yaml, mapping, non_negative, number, opt, positive, sequence, string
from .vehicle import Vehicle, load_vehicle

__all__ = ["Traffic", "TrainType", "Dip", "load_traffic"]

AXLES_PER_VEHICLE = 4


@dataclass(frozen=True)
class TrainType:
    """One kind of train: consist ``((vehicle_name, count), ...)``, daily frequency, speed distribution."""

    name: str
    consist: tuple[tuple[str, int], ...]
    trains_per_day: float
    speed_mean_kmh: float
    speed_std_kmh: float


@dataclass(frozen=True)
class Dip:
    """A crossing dip (symmetric V, depth over length) and its normalised weight in the mix."""

    depth_m: float
    length_m: float
    weight: float
    label: str = ""


@dataclass(frozen=True, eq=False)
class Traffic:
    """A validated traffic mix with its vehicles loaded."""

    name: str
    description: str
    source: str
    path: Path | None
    trains: tuple[TrainType, ...]
    dips: tuple[Dip, ...]
    days_per_year: float
    vehicles: dict[str, Vehicle] = field(default_factory=dict)

    def _per_day(self, per_vehicle) -> float:
        return sum(t.trains_per_day * sum(n * per_vehicle(self.vehicles[v]) for v, n in t.consist)
                   for t in self.trains)

    @property
    def gross_tonnes_per_day(self) -> float:
        return self._per_day(lambda v: v.total_mass_kg / 1e3)

    @property
    def mgt_per_year(self) -> float:
        return self.gross_tonnes_per_day * self.days_per_year / 1e6

    @property
    def axles_per_day(self) -> float:
        return self._per_day(lambda v: AXLES_PER_VEHICLE)


def _vehicle(node: Node, base: Path, cache: dict[str, Vehicle]) -> str:
    name = string(node)
    if name not in cache:
        candidate = (base / name) if ("/" in name or name.endswith((".yaml", ".yml"))) else None
        try:
            cache[name] = load_vehicle(candidate if candidate is not None else name)
        except ConfigError as exc:
            if exc.key is not None or exc.file is not None:
                raise  # the vehicle file exists but is invalid: its own message says why
            raise node.fail(f"the name of a vehicle config (unknown vehicle; bundled: "
                            f"{', '.join(bundled_names('vehicles'))})", name) from None
    return name


def load_traffic(name_or_path: str | os.PathLike[str]) -> Traffic:
    """Load and validate a traffic config and the vehicles it names.

    Raises:
        ConfigError: missing file, syntax error, invalid value, unknown vehicle, or a
            dip weight that is not positive.
    """
    path = config_path("traffic", name_or_path)
    root = load_yaml(path, display_name(path))
    top = mapping(root, ("name", "source", "trains", "days_per_year"), ("description", "dips"))
    vehicles: dict[str, Vehicle] = {}
    trains = []
    for item in sequence(top["trains"], min_len=1, max_len=1000):
        tk = mapping(item, ("name", "consist", "trains_per_day", "speed_kmh"), ("source",))
        consist = []
        for entry in sequence(tk["consist"], min_len=1, max_len=100):
            ek = mapping(entry, ("vehicle", "count"))
            consist.append((_vehicle(ek["vehicle"], path.parent, vehicles),
                            int(number(ek["count"], ge=1, integer=True))))
        sk = mapping(tk["speed_kmh"], ("mean", "std"))
        if "source" in tk:
            string(tk["source"])
        trains.append(TrainType(name=string(tk["name"]), consist=tuple(consist),
                                trains_per_day=positive(tk["trains_per_day"]),
                                speed_mean_kmh=positive(sk["mean"]), speed_std_kmh=non_negative(sk["std"])))
    raw_dips = []
    for item in sequence(opt(top, "dips", [], root), max_len=1000):
        dk = mapping(item, ("depth_mm", "length_m", "weight"), ("source", "label"))
        if "source" in dk:
            string(dk["source"])
        label = string(dk["label"]) if "label" in dk else ""
        raw_dips.append((non_negative(dk["depth_mm"]) * 1e-3, positive(dk["length_m"]), positive(dk["weight"]), label))
    total = sum(d[2] for d in raw_dips)
    return Traffic(
        name=string(top["name"]),
        description=string(opt(top, "description", "", root), allow_empty=True),
        source=string(top["source"]),
        path=path,
        trains=tuple(trains),
        dips=tuple(Dip(d, length, w / total, label) for d, length, w, label in raw_dips),
        days_per_year=number(top["days_per_year"], gt=0.0, le=366.0),
        vehicles=vehicles,
    )
