"""The lab: the command line, the batch runner, the part store of resumable runs, the
registry of paradigms, study files, and the runs behind power, fitting and the sweeps.

Nothing else imports it: the model (`infantsim`), `infantsim.stimuli`,
`infantsim.paradigms` and `infantsim.analysis` work without it, and the lab uses them all
(tests/test_layout.py checks the direction).
"""
