# placeholder: filled in by the interop work
