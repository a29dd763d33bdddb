<ServerManagerConfiguration>
  <ProxyGroup name="sources">
    <SourceProxy name="RBFOctreeReader" class="vtkRBFOctreeReader" label="RBF Octree Reader">
      <Documentation short_help="Read an RBF octree (.rbf)."
                     long_help="Reads a .rbf file written by RBF Octree Fit / Save Data or the rbf tool.">
        Reads the octree of Gaussian RBFs from a .rbf file into a vtkHyperTreeGrid (one
        cell per RBF; the fit's statistics in the field data). MaximumLevel reads only the
        first levels: the file is in breadth-first order, so a prefix is a coarser octree
        (progressive loading). Malformed files are rejected with a message.
      </Documentation>
      <StringVectorProperty name="FileName" command="SetFileName" animateable="0"
                            number_of_elements="1" panel_visibility="never">
        <FileListDomain name="files" />
        <Documentation>The .rbf file.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="MaximumLevel" command="SetMaximumLevel" default_values="0"
                         number_of_elements="1">
        <IntRangeDomain name="range" min="0" max="24" />
        <Documentation>
          Number of levels read from the top (1 = the root RBF only); 0 reads them all.
        </Documentation>
      </IntVectorProperty>
      <Hints>
        <ReaderFactory extensions="rbf" file_description="RBF Octree Files" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
