"""Where the head is and how it gets there: the pose chain from room to head, putting the cell in
place, and the planner's view of a station."""
