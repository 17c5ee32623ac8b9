"""Stage 1, contours: generators that each contribute candidate curves (all selected ones
run): mesh-edge contours, level sets, suggestive contours, intersections, cast shadows."""
