"""Helpers the tests share (imported as `tests.helpers.<module>`): synthetic grasp scenes,
the fuzzing harness, figure readability checks, small data folders."""
