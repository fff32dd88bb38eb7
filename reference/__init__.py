"""Plain-numpy statements of the native core's contracts (pillarizer, per-pillar statistics, ray caster),
independent of the C++: the tests check the native code against them, the benchmarks time against them.
Not shipped in the wheel."""
