"""The calibrations the cell makes: the head (ChArUco board), the head on the flange (hand-eye)
and colour (ColorChecker), with their artefacts, board views and files."""
