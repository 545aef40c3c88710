"""The figures the book shows. Each function takes data (states, a DataFrame, a table of the
paper's numbers, a config) and returns a matplotlib Figure, or HTML for an animation; none of
them trains or simulates anything.

Figures are made with pyplot, so a notebook shows them when the cell ends (do not also end the
cell with the figure, or it is drawn twice); the animation's figure is kept out of pyplot so
that only the player is shown.

The modules, by job (every name is re-exported here, so ``plots.<name>`` is the way to call it):

* :mod:`.style`: ``set_style``, the one model order and colours (``MODEL_ORDER``,
  ``MODEL_COLORS``, ``model_palette``) and shared helpers such as ``wrap_xticklabels``.
* :mod:`.levels`: reference lines (random policy, scripted teams, the paper's value) in one
  style each, named in the legend: ``draw_levels``, ``add_to_legend``.
* :mod:`.boards`: boards as the environment renders them, panels of them and an episode's
  animation (chapter 01 and after).
* :mod:`.figures`: statistics figures: success bars, histograms, learning-rate schedules,
  learning curves, per-seed results.
* :mod:`.comparisons`: paired seeds, our values against the paper's.
* :mod:`.capacity`: the capacity study (chapter 04): the K x M grid, scatter and effects.
* :mod:`.ic`: Intention Communication's analysis (chapter 05): attention maps, message usage,
  probe bars.
* :mod:`.scaling`: chapter 06 (Table 5): scripted references, learning curves with their
  reference lines, Table 5 beside the paper, message ablations.
* :mod:`.plans`: chapter 09: training curves per grid, steps to solve against the grid, what a
  held-out decoder reads from the messages, per seed; the intention task's scores beside its
  scripted teams.
* :mod:`.diagrams`: the LDC and IC architecture diagrams, their sizes read from a config.
"""

from __future__ import annotations

from .boards import (
    GifAnimation,
    board_legend_handles,
    draw_board,
    episode_animation,
    plot_boards,
)
from .capacity import plot_capacity_effects, plot_capacity_grid, plot_capacity_scatter
from .comparisons import plot_against_paper, plot_paired_seeds
from .diagrams import ArchitectureConfig, plot_ic_architecture, plot_ldc_architecture
from .figures import (
    plot_histograms,
    plot_learning_curves,
    plot_lr_schedules,
    plot_seed_results,
    plot_success_bars,
)
from .headline import plot_headline
from .ic import plot_attention_maps, plot_message_usage, plot_probe_bars
from .levels import REFERENCE_STYLES, add_to_legend, draw_levels, level_handles, level_style
from .plans import (
    plot_deadline_scores,
    plot_decoding,
    plot_solve_curves,
    plot_steps_to_solve,
)
from .scaling import (
    plot_ablation_effects,
    plot_scripted_references,
    plot_table5_against_paper,
    plot_training_curves,
)
from .style import (
    MODEL_COLORS,
    MODEL_ORDER,
    OTHER_COLORS,
    SCHEME_COLORS,
    VisionRange,
    hue_colours,
    model_palette,
    other_palette,
    set_style,
    wrap_xticklabels,
)

__all__ = [
    "MODEL_COLORS",
    "MODEL_ORDER",
    "OTHER_COLORS",
    "REFERENCE_STYLES",
    "SCHEME_COLORS",
    "ArchitectureConfig",
    "GifAnimation",
    "VisionRange",
    "add_to_legend",
    "board_legend_handles",
    "draw_board",
    "draw_levels",
    "episode_animation",
    "hue_colours",
    "level_handles",
    "level_style",
    "model_palette",
    "other_palette",
    "plot_ablation_effects",
    "plot_against_paper",
    "plot_attention_maps",
    "plot_boards",
    "plot_capacity_effects",
    "plot_capacity_grid",
    "plot_capacity_scatter",
    "plot_deadline_scores",
    "plot_decoding",
    "plot_headline",
    "plot_histograms",
    "plot_ic_architecture",
    "plot_ldc_architecture",
    "plot_learning_curves",
    "plot_lr_schedules",
    "plot_message_usage",
    "plot_paired_seeds",
    "plot_probe_bars",
    "plot_scripted_references",
    "plot_seed_results",
    "plot_solve_curves",
    "plot_steps_to_solve",
    "plot_success_bars",
    "plot_table5_against_paper",
    "plot_training_curves",
    "set_style",
    "wrap_xticklabels",
]
