"""The nightly alignment (`cell align`): a day's measurements aligned on Dask into aligned nodes
and an exported model."""
