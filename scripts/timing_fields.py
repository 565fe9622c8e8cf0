"""The fields a rerun of the same runs may change, named once for every equality check.

Run files (`runs/LEARNER-seedK.json`) record what the machine measured (wall and CPU seconds,
where the time went), what it ran on (threads, physics build, CPU model) and where a run
resumed from a checkpoint; summaries
(`summary.json`) record the mean wall time of each learner's runs and where it went. None of
them is a result: two runs of the same (task, dataset size, learner, seed, config) agree on
everything else, bit for bit. Every script that compares runs or summaries for equality leaves
out these fields and only these:

- scripts/same-runs.py (reruns against committed run files),
- scripts/slurm/local-cluster-test.sh (shards merged against one process).

`compare report` merges two files of one run that differ only in RUN; the compare crate names
the same lists (`run_file::MEASURED_FIELDS`, `summary::MEASURED_FIELDS`), and its test
`the_timing_fields_are_named_once` keeps them equal to these.

    import timing_fields
    timing_fields.without(json.load(f), timing_fields.SUMMARY)
"""

# Fields of a run file.
RUN = frozenset({"wall_seconds", "cpu_seconds", "time_spent", "threads", "physics_build", "cpu", "resumed_at"})

# Fields of a summary, at any depth (per learner, in every comparison of a grid).
SUMMARY = frozenset({"mean_wall_seconds", "mean_time_spent"})


def without(value, fields):
    """`value` (parsed JSON) with every object's keys in `fields` removed, at any depth."""
    if isinstance(value, dict):
        return {k: without(v, fields) for k, v in value.items() if k not in fields}
    if isinstance(value, list):
        return [without(v, fields) for v in value]
    return value
