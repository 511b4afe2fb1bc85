"""Classical reference methods run on the raw data through admbench's own readers (KISS-ICP)."""

from admbench.baseline.kiss import KissIcpResult, run_kiss_icp

__all__ = ["KissIcpResult", "run_kiss_icp"]
