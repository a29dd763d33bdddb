<ServerManagerConfiguration>
  <ProxyGroup name="sources">
    <SourceProxy name="RBFParallelOctreeReader" class="vtkRBFParallelOctreeReader"
                 label="RBF Parallel Octree Reader">
      <Documentation short_help="Read a parallel RBF octree (.prbf index + .rbf pieces)."
                     long_help="Reads an RBF octree written in pieces (by N ranks or rbf fit --pieces) on any number of ranks.">
        Reads the index (.prbf) and the .rbf file of every piece it lists. Each rank reads a
        contiguous block of the pieces; the output is a partitioned dataset with one RBF
        octree (vtkHyperTreeGrid) per piece, each with the box it is authoritative for
        (field data RBFPieceBounds). A missing or corrupt piece file is an error naming it.
      </Documentation>
      <StringVectorProperty name="FileName" command="SetFileName" animateable="0"
                            number_of_elements="1" panel_visibility="never">
        <FileListDomain name="files" />
        <Documentation>The .prbf index file.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="MaximumLevel" command="SetMaximumLevel" default_values="0"
                         number_of_elements="1">
        <IntRangeDomain name="range" min="0" max="24" />
        <Documentation>
          Number of levels read from the top of every piece; 0 reads them all.
        </Documentation>
      </IntVectorProperty>
      <Hints>
        <ReaderFactory extensions="prbf" file_description="RBF Parallel Octree Files" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
