target_sources(charanim PRIVATE extract.cpp chan_vese.cpp character_regions.cpp grabcut_refine.cpp grabcut_solve.cpp band_refine.cpp
                                soft_alpha.cpp overlay.cpp edge_proposals.cpp)
