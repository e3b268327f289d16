# placeholder: filled in by the python work
