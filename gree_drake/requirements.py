"""The DSN's pointing requirements the results are held against, mdeg (3
sigma) by band: the one home of the figures the error budget, the design
summary and the LQG summary compare with. No source for them is cited in this
repository; docs/error_budget.md states them as the DSN's."""

#: The requirement of each band, mdeg, 3 sigma.
DSN_POINTING_MDEG = {"S": 28.0, "X": 8.0, "Ka": 2.0}
