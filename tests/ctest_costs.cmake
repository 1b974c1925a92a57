# Read by CTest after the discovered tests: the longest GoogleTest tests' costs (seconds on
# 2 cores at dc05c76), so that a run with no cost data yet (a clean clone, as in CI) starts
# them first instead of late in the declared order (the stress sample's cost is in
# CMakeLists.txt). CTest's own measured costs replace these once
# build/Testing/Temporary/CTestCostData.txt exists. CTest ignores a name it does not know,
# so a renamed test only loses its early start.
set_tests_properties(Cli.SharedRealPartsRunAndBadOnesAreRefused PROPERTIES COST 388)
set_tests_properties(Cli.RealPartsAtTheirOwnSizeGiveValidToolpaths PROPERTIES COST 149)
set_tests_properties(Compensate.PaperCheckCornerCubeBottom PROPERTIES COST 135)
set_tests_properties(Cli.CrossingsUntangledInTheLastMeshingStillLetItSplitWhatIsBeyond PROPERTIES COST 90)
set_tests_properties(CliSimulate.ToolpathOfACubePredictsTheCube PROPERTIES COST 84)
set_tests_properties(CliJob.TwelvePartsMatchSinglePartRuns PROPERTIES COST 80)
