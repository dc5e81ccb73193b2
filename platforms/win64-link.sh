#!/bin/sh
# rustc's linker for x86_64-pc-windows-gnu (package.py --platforms, in the chroot): MinGW's gcc,
# with the export list that rustc writes (a .def file among the arguments) cut to the FMI
# functions, the rule of exports.map (fmi2*). rustc would also export the C callbacks of
# dependencies, e.g. fmi-sys's importer-side callback_log.
# rustc passes the file to gcc as -Wl,<dir>/list.def.
for arg in "$@"; do
    case "$arg" in
        *.def)
            def="${arg#-Wl,}"
            [ -f "$def" ] || { echo "win64-link.sh: no export list $def" >&2; exit 1; }
            # Keep the header lines (EXPORTS, LIBRARY), drop every export not named fmi2*
            # (rustc writes one name a line, indented and quoted).
            sed -i -E '/^[[:space:]]+[^[:space:]]/{/^[[:space:]]+"?fmi2/!d}' "$def"
            ;;
    esac
done
exec x86_64-w64-mingw32-gcc "$@"
