"""cell.demo.job."""
