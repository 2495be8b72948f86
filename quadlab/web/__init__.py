"""The book's live players: what a page needs to run a learned policy in the reader's browser.

============================  =================================================================
module                        what it holds
============================  =================================================================
:mod:`.export`                a run folder's body, gait map, task, actor and starting states as
                              one JSON document (or a script that registers it, for ``file://``)
:mod:`.play`                  ``quadlab.play``: the player in a notebook output (JupyterLab)
:mod:`.player_bench`          ``python -m quadlab.bench player``: the player's speed and frames
============================  =================================================================

The player itself is JavaScript, in ``book/_static/player`` (``sim.js`` steps the physics with
MuJoCo compiled to WebAssembly, ``player.js`` draws it and gives the controls).
"""

from quadlab.web.export import (
    EXPORT_FORMAT,
    EXPORT_VERSION,
    PLAYER_CONDITIONS,
    ExportRefused,
    export_policy,
    export_runs,
    export_trained,
    player_runs,
    write_export,
    write_policies,
)

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_VERSION",
    "PLAYER_CONDITIONS",
    "ExportRefused",
    "export_policy",
    "export_runs",
    "export_trained",
    "player_runs",
    "write_export",
    "write_policies",
]
