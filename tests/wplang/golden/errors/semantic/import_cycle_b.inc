import "import_cycle_a.inc";
