# imports import_cycle_b.inc, which imports this file
import "import_cycle_b.inc";
