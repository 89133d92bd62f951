"""Evaluation over many scenes: statistics (Wilson intervals, summaries, targets), the resumable
parallel runner (local processes or Ray), one-factor sweeps, the rigid-vs-slip comparison, the
report tables and the results' provenance (``manifest.json``). No figures: see
:mod:`reorient.viz`.
"""

from reorient.evaluation.compare import (
    Comparison,
    ModeStats,
    compare_modes,
    is_plannable,
    paired_rows,
    pose_key,
    scene_objects,
)
from reorient.evaluation.manifest import (
    code_commit,
    cpu_model,
    package_versions,
    write_manifest,
)
from reorient.evaluation.report import (
    format_comparison,
    format_summary,
    format_targets,
)
from reorient.evaluation.runner import (
    BACKENDS,
    TrialsFileWarning,
    evaluate,
    read_rows,
    run_one_scene,
    select_rows,
)
from reorient.evaluation.stats import (
    TARGETS,
    check_targets,
    summarize,
    wilson_interval,
)
from reorient.evaluation.sweep import (
    SWEEP_THRESHOLD,
    format_sweep,
    sweep,
    value_folder,
)

__all__ = [
    "BACKENDS",
    "SWEEP_THRESHOLD",
    "TARGETS",
    "Comparison",
    "ModeStats",
    "TrialsFileWarning",
    "check_targets",
    "code_commit",
    "compare_modes",
    "cpu_model",
    "evaluate",
    "format_comparison",
    "format_summary",
    "format_sweep",
    "format_targets",
    "is_plannable",
    "package_versions",
    "paired_rows",
    "pose_key",
    "read_rows",
    "run_one_scene",
    "scene_objects",
    "select_rows",
    "summarize",
    "sweep",
    "value_folder",
    "wilson_interval",
    "write_manifest",
]
