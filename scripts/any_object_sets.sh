# The any-object studies' three sets, said once; sourced by any_object_study.sh,
# any_object_depth_study.sh and unknown_object_study.sh (each with its own options).
#   run_sets DIR HIDE ARGS...   evaluate each set into DIR/<set> with ARGS; HIDE goes before each
#                               scan's kind ("" or "unknown:": the kind hidden from the robot;
#                               the cuboid and cylinder are always known)
#   boxes: sugar_box, tomato_soup_can, potted_meat_can; flat: pudding_box, gelatin_box,
#   bleach_cleanser; primitives: cuboid, cylinder, bottle
run_sets() {
    local dir=$1 hide=$2
    shift 2
    "$PY" -m reorient evaluate "$@" \
        --objects "${hide}sugar_box,${hide}tomato_soup_can,${hide}potted_meat_can" --out "$dir/boxes"
    "$PY" -m reorient evaluate "$@" \
        --objects "${hide}pudding_box,${hide}gelatin_box,${hide}bleach_cleanser" --out "$dir/flat"
    "$PY" -m reorient evaluate "$@" --objects "cuboid,cylinder,${hide}bottle" \
        --out "$dir/primitives"
}
