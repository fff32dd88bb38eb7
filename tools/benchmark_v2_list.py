"""Writes config/benchmark_v2.yaml's sequence list (run once; the YAML is what is committed and read)."""

HEADER = """# Benchmark v2: mixed sensors, mounts and scenes (the shipped model's training and test data).
#   cad-sim benchmark --config config/benchmark_v2.yaml --out data/benchmark_v2
# `randomise: true` draws the sensor (unless given), platform, mount height (robots 0.3-1.2 m, cars
# 1.5-2.2 m), tilt (up to 5 deg), driver artefacts and scene parameters from the sequence's seed
# (cad_train/sim/randomise.py); the drawn values are written into the saved benchmark.yaml and each
# meta.json. v1 (config/benchmark.yaml) stays as it was. Written by tools/benchmark_v2_list.py.
name: cad-sim-benchmark-v2
sequences:"""
TRAIN = [("street", 20, "A"), ("canal", 5, "A"), ("park", 7, "B"), ("indoor_corridor", 4, "B"), ("stair_hall", 4, "B")]
# Street sensors given for the first ones, so that the real scans' LiDARs are certainly in the set.
STREET_SENSORS = ["hdl64", "hdl64", "hdl64", "os1-128", "vls128", "os1-32-gradient", "vlp16", "os2-64", "os1-64"]
# and every other sensor model at least once elsewhere (robot sensors where robots go).
OTHER_SENSORS = {
    "canal": ["vlp32c", "hdl32e", "pandar64", "os2-32"],
    "park": ["os2-128", "os0-64", "vlp16", "os1-32"],
    "indoor_corridor": ["livox-mid360", "os0-128"],
    "stair_hall": ["pandar-xt32", "os0-32"],
}
VAL = [("street", "hdl64", "A"), ("park", None, "B"), ("stair_hall", None, "B"), ("street", "os1-64", "A")]
TEST = [("street", "hdl64", "A"), ("street", "vls128", "A"), ("street", "os1-128", "A"),
        ("street", "os1-32-gradient", "A"), ("street", "pandar64", "A"), ("street", "vlp16", "A"),
        ("canal", "vlp32c", "A"), ("park", "hdl32e", "B"),
        ("park", "os0-64", "B"), ("indoor_corridor", "os0-128", "B"), ("indoor_corridor", "livox-mid360", "B"),
        ("stair_hall", "vlp16", "B"), ("stair_hall", "pandar-xt32", "B"), ("street", "os2-64", "A")]  # fmt: skip
# Scenes no training sequence has: off-road, campus, parking (how the model meets the unseen).
UNSEEN = [("trail", "os1-64", "B", {}), ("trail", "vlp16", "B", {"paved": True}), ("parking_lot", "hdl64", "A", {}),
          ("parking_lot", "os0-64", "A", {})]  # fmt: skip


def entry(name, scenario, seed, frames, split, group, sensor=None, params=None):
    text = f"  - {{sequence: {name}, scenario: {scenario}, seed: {seed}, frames: {frames}, split: {split}, "
    text += f"group: {group}, randomise: true" + (f", sensor: {sensor}" if sensor else "")
    return text + (f", params: {params}" if params else "") + "}"


def main() -> None:
    lines, seed = [HEADER], 1000
    for scenario, count, group in TRAIN:
        for i in range(count):
            seed += 1
            given = STREET_SENSORS if scenario == "street" else OTHER_SENSORS[scenario]
            sensor = given[i] if i < len(given) else None
            lines.append(entry(f"train_{scenario}_{i + 1}", scenario, seed, 60, "train", group, sensor))
    for i, (scenario, sensor, group) in enumerate(VAL):
        lines.append(entry(f"val_{scenario}_{i + 1}", scenario, 3000 + i, 20, "val", group, sensor))
    for i, (scenario, sensor, group) in enumerate(TEST):
        name = f"test_{scenario}_{sensor.replace('-', '')}"
        lines.append(entry(name, scenario, 4000 + i, 25, "test", group, sensor))
    for i, (scenario, sensor, group, params) in enumerate(UNSEEN):
        name = f"test_{scenario}{'_paved' if params else ''}_{sensor.replace('-', '')}"
        lines.append(entry(name, scenario, 4100 + i, 25, "test", group, sensor, params))
    with open("config/benchmark_v2.yaml", "w") as out:
        out.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
