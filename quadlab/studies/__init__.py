"""The chapters' studies, each a small module built on the layers below.

============================  =================================================================
module                        what it studies
============================  =================================================================
:mod:`.passive`               drop tests and free vibrations of the unpowered body
:mod:`.resonance`             driven joints: amplitude, work per cycle, energy returned
:mod:`.energetics`            hip height; energy against distance of hand-made rhythms
:mod:`.controllers`           hand-made rhythmic (sine) policies
:mod:`.symmetry`              left-right and trot-pace twins of a policy
:mod:`.delays`                delayed actions and hidden state
:mod:`.clips`                 labelled gait videos
:mod:`.live_training`         a run short enough to train in class
============================  =================================================================
"""
