# example plan files are compiled by the main job (README)
